#version 330 core
// The scene program: paper Eq. 5 (Blinn-Phong, ambient from the 24-hour texture)
// and Eq. 6 (day/night blend), then the haze along the view ray (include/fog.glsl), then
// one sRGB encode.
// The numpy oracle of the same maths is simplugin/lighting.py.
//
// Per-frame constants: the Eq. 6 weight u_w and the ambient light u_ipa depend on the
// frame's time and weather only. The renderer computes them once per frame on the CPU
// (simplugin.lighting.day_weight and ambient_at, the same interpolation of the same
// ambient table as include/timeofday.glsl does on the texture; tests/test_frame_constants.py
// holds the two to 1/255) and passes them as uniforms.
//
// Per-vertex diffuse: ka * Ipa + kd * Ipd * max(L.N, 0) is computed per vertex and
// interpolated. For a flat face under the directional sun it is the same at the three
// vertices, so exact. Vertices of curved surfaces (triangles whose vertex normals differ)
// carry layer + 32 (simplugin.render.meshdata.SMOOTH_FLAG) and get the diffuse term per
// fragment, as before. The specular term and the fog stay per fragment.
//
// Switches (#define): INSTANCED (per-instance model matrix), NO_SPECULAR (the adapt
// policy's last levels, and any frame with the sun down), EQ6_DAY / EQ6_NIGHT (w = 1 / 0:
// see main()), UBO (the per-frame uniforms in one uniform block, GL 3.1+), VERTEX_LIT (the
// adapt policy's last level, always with NO_SPECULAR: the diffuse light of curved surfaces,
// the moonlight and the haze per vertex, interpolated; the fragment only fetches, blends
// and encodes. Not the paper's per-pixel maths: docs/rendering.md shows the difference),
// GBUFFER (the static layer's draws: the same colour, and beside it what Eq. 5-6 and the
// haze need of each pixel that does not depend on the light, for relight.glsl; the full
// Eq. 6 blend with both fetches, so never with EQ6_DAY, EQ6_NIGHT or VERTEX_LIT).

#include "include/frame.glsl"
#include "include/blinnphong.glsl"
uniform vec4 u_material[32];     // (ka, kd, ks, n) per material
uniform vec3 u_albedo_mean[32];  // linear mean of each material's day texture (moonlight)

#if defined VERTEX_LIT && !defined NO_SPECULAR
#error "VERTEX_LIT is built with NO_SPECULAR only"
#endif
#if defined GBUFFER && (defined EQ6_DAY || defined EQ6_NIGHT || defined VERTEX_LIT)
#error "GBUFFER is built with the full Eq. 6 blend only"
#endif

#if defined VERTEX_SHADER

#ifdef VERTEX_LIT
#include "include/fog.glsl"
out float v_fog;                 // the haze transmittance of this vertex
out vec3 v_moon;                 // the moonlight on this vertex's material
#endif

in vec3 in_position;
in vec3 in_normal;
in vec2 in_texcoord_0;
in float in_layer;          // material index = layer of the day/night texture arrays

#ifdef INSTANCED
in mat4 in_model;           // per instance: levels of detail of repeated objects, movers
#endif
// the model matrix is rigid: mat3(in_model) transforms normals. Without INSTANCED the
// vertices are in world space already (the static batch): no matrix at all.

out vec3 v_to_eye;               // eye - world position
out vec3 v_normal;
out vec3 v_uvl;                  // texture coordinates, layer
out vec3 v_diffuse;              // ka * Ipa + kd * Ipd * max(L.N, 0), for flat faces
flat out int v_smooth;           // 1: a curved surface, diffuse per fragment
flat out int v_material;         // the material (v_uvl.z interpolated is not exact: 3.998)

void main() {
#ifdef INSTANCED
    vec4 world = in_model * vec4(in_position, 1.0);
    vec3 N = mat3(in_model) * in_normal;
#else
    vec4 world = vec4(in_position, 1.0);
    vec3 N = in_normal;
#endif
    v_to_eye = u_eye - world.xyz;
    v_normal = N;
    float code = floor(in_layer + 0.5);              // layer + 32 on curved surfaces
    float layer = mod(code, 32.0);
    v_smooth = code >= 32.0 ? 1 : 0;
    v_uvl = vec3(in_texcoord_0, layer);
    v_material = int(layer);
    vec4 m = u_material[int(layer)];
    v_diffuse = diffuse_light(m, normalize(N));
#ifdef VERTEX_LIT
    v_fog = fog_transmittance(u_eye, world.xyz, u_fog_beta, u_fog_top);
    v_moon = u_moon_ambient * m.x * u_albedo_mean[int(layer)];
#endif
    gl_Position = m_viewproj * world;
}

#elif defined FRAGMENT_SHADER

#include "include/colour.glsl"
#include "include/fog.glsl"

in vec3 v_to_eye;
in vec3 v_normal;
in vec3 v_uvl;
in vec3 v_diffuse;
flat in int v_smooth;
flat in int v_material;
#ifdef VERTEX_LIT
in float v_fog;
in vec3 v_moon;
#endif

uniform sampler2DArray u_day;    // sRGB albedo, one layer per material
uniform sampler2DArray u_night;  // sRGB night colour with local lights baked in

layout(location = 0) out vec4 f_colour;
#ifdef GBUFFER
// the static layer's G-buffer (simplugin.render.staticlayer.GBUFFER_TARGETS), RGBA16F
layout(location = 1) out vec4 g_day;     // rgb: the day texture (linear); a: the material
layout(location = 2) out vec4 g_night;   // rgb: the night texture (linear)
layout(location = 3) out vec4 g_normal;  // xyz: the unit normal
layout(location = 4) out vec4 g_to_eye;  // xyz: eye - world position, metres
#endif

void main() {
#ifdef GBUFFER
    g_day = vec4(texture(u_day, v_uvl).rgb, float(v_material));
    g_night = vec4(texture(u_night, v_uvl).rgb, 0.0);
    g_normal = vec4(normalize(v_normal), 0.0);
    g_to_eye = vec4(v_to_eye, 0.0);
#endif
    // The Eq. 6 weight is the same for the whole frame. llvmpipe runs both sides of a
    // branch even when its condition is uniform, so the renderer picks a program variant
    // per frame instead (Renderer._variant): EQ6_DAY when w = 1 (no night fetch), EQ6_NIGHT
    // when w = 0 (no day lighting), neither through dawn and dusk; NO_SPECULAR while the
    // sun is down. Each variant gives the same value as the full blend at its w.
    float w = u_w;
    vec3 colour = vec3(0.0);
#if !defined EQ6_NIGHT
#if !defined EQ6_DAY
    if (w > 0.0)     // the blend: both sides run, but LLVM keeps fewer values live this way
#endif
    {
        vec3 albedo = texture(u_day, v_uvl).rgb;
        vec3 light = v_diffuse;
#ifndef VERTEX_LIT
        vec4 m = u_material[v_material];
        vec3 N = normalize(v_normal);
        if (v_smooth != 0) {   // a curved surface: Eq. 5's diffuse term per fragment
            light = diffuse_light(m, N);
        }
#endif
        vec3 day = light * albedo;
#ifndef NO_SPECULAR
        day += specular_light(m, N, v_to_eye);
#endif
        colour = day * w;
    }
#endif
#if !defined EQ6_DAY
#if !defined EQ6_NIGHT
    if (w < 1.0)
#endif
    {
        vec3 night = texture(u_night, v_uvl).rgb;
        // moonlight on the material's mean albedo (simplugin.moon): no texture fetch
#ifdef VERTEX_LIT
        night += v_moon;
#else
        night += u_moon_ambient * u_material[v_material].x * u_albedo_mean[v_material];
#endif
        colour += night * (1.0 - w);
    }
#endif
    // the haze along the view ray inside the boundary layer (include/fog.glsl)
#ifdef VERTEX_LIT
    float fog = v_fog;
#else
    float fog = fog_transmittance(u_eye, u_eye - v_to_eye, u_fog_beta, u_fog_top);
#endif
    colour = mix(u_fog_colour, colour, fog);
    f_colour = vec4(linear_to_srgb(colour), 1.0);
}

#endif
