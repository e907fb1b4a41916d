#version 330 core
// The scene program: paper Eq. 5 (Blinn-Phong, ambient from the 24-hour texture)
// and Eq. 6 (day/night blend), then the haze along the view ray (include/fog.glsl), then
// one sRGB encode.
// The numpy oracle of the same maths is simplugin/lighting.py.

// The Eq. 6 weight and the ambient light Ipa depend on uniforms only, so they are the
// same for every vertex and fragment of a frame. The vertex shader evaluates them and
// hands them on as flat varyings: once per vertex instead of once per fragment.

#if defined VERTEX_SHADER

#include "include/timeofday.glsl"

in vec3 in_position;
in vec3 in_normal;
in vec2 in_texcoord_0;
in float in_layer;          // material index = layer of the day/night texture arrays

#ifdef INSTANCED
in mat4 in_model;           // per instance (levels of detail of repeated objects)
#define MODEL in_model
#else
uniform mat4 m_model;
#define MODEL m_model
#endif
uniform mat4 m_viewproj;    // the model matrix is rigid: mat3(MODEL) transforms normals

uniform sampler2D u_ambient;     // linear RGB, rows = weathers, columns = time of day
uniform float u_time;            // local seconds of day
uniform vec4 u_keyframes;        // t2, t4, t6, t7
uniform vec3 u_weather;          // row a, row b, mix
uniform float u_ambient_gain;    // weather exposure (simplugin.frame.weather_exposure)

out vec3 v_world;
out vec3 v_normal;
out vec2 v_uv;
flat out int v_layer;
flat out float v_w;              // Eq. 6 weight of the lit day colour
flat out vec3 v_ipa;             // Eq. 5 ambient light

void main() {
    vec4 world = MODEL * vec4(in_position, 1.0);
    v_world = world.xyz;
    v_normal = mat3(MODEL) * in_normal;
    v_uv = in_texcoord_0;
    v_layer = int(in_layer + 0.5);
    v_w = day_weight(u_time, u_keyframes);
    v_ipa = ambient_at(u_ambient, u_time, u_weather) * u_ambient_gain;
    gl_Position = m_viewproj * world;
}

#elif defined FRAGMENT_SHADER

#include "include/colour.glsl"
#include "include/fog.glsl"

in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;
flat in int v_layer;
flat in float v_w;
flat in vec3 v_ipa;

uniform sampler2DArray u_day;    // sRGB albedo, one layer per material
uniform sampler2DArray u_night;  // sRGB night colour with local lights baked in
uniform vec4 u_material[32];     // (ka, kd, ks, n) per material

uniform vec3 u_eye;
uniform vec3 u_sun_dir;          // unit, towards the sun
uniform vec3 u_ipd;              // direct sun, diffuse
uniform vec3 u_ips;              // direct sun, specular
uniform float u_fog_beta;        // Koschmieder 3.912 / visibility, per metre
uniform vec3 u_fog_colour;       // linear
uniform float u_fog_top;         // top of the haze layer, world y (include/fog.glsl)
uniform vec3 u_moon_ambient;     // moonlight at night, on ka * albedo (simplugin.moon)

out vec4 f_colour;

void main() {
    // Eq. 6 weight first: it is the same for the whole frame (it depends on the time
    // only), so these branches are coherent and skip the texture that does not count.
    float w = v_w;
    vec3 colour = vec3(0.0);
    if (w > 0.0) {
        vec4 m = u_material[v_layer];
        vec3 albedo = texture(u_day, vec3(v_uv, float(v_layer))).rgb;
        vec3 N = normalize(v_normal);
        vec3 V = normalize(u_eye - v_world);
        vec3 L = u_sun_dir;
        vec3 H = normalize(L + V);
        vec3 ipa = v_ipa;
        vec3 day = m.x * ipa * albedo
                 + m.y * u_ipd * max(dot(L, N), 0.0) * albedo
                 + m.z * u_ips * pow(max(dot(N, H), 0.0), m.w);
        colour = day * w;
    }
    if (w < 1.0) {
        vec3 night = texture(u_night, vec3(v_uv, float(v_layer))).rgb;
        if (u_moon_ambient.g > 0.0)  // moonlight on the albedo (uniform: coherent; no moon, no fetch)
            night += u_moon_ambient * u_material[v_layer].x * texture(u_day, vec3(v_uv, float(v_layer))).rgb;
        colour += night * (1.0 - w);
    }

    float fog = fog_transmittance(u_eye, v_world, u_fog_beta, u_fog_top);
    colour = mix(u_fog_colour, colour, fog);
    f_colour = vec4(linear_to_srgb(colour), 1.0);
}

#endif
