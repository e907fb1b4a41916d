#version 330 core
// Background sky (numpy oracle: simplugin.sky.sky_colour). The colour of each view
// direction comes from the frame's dome table (simplugin.sky.SkyDome at the sun's
// elevation, mixed for the weather on the CPU): one bilinear lookup at
//   u = ((1 - cos(angle to the sun)) / 2) ^ 0.25,   v = sqrt(view elevation / 90 deg),
// both dense where the sky changes fast (at the sun, at the horizon). Below the horizon
// the horizon colour fades to the ground colour. Then the sun disc and its glow, the
// moon disc, and the haze along the view ray through the boundary layer (include/fog.glsl):
// the zenith crosses only the layer, the horizon fades into the fog colour.
//
// Two programs (simplugin.render.skypass), both drawn last at the far plane over the
// pixels the scene left uncovered:
//   DOME  a mesh of view directions around the eye, dense at the horizon; the sky without
//         the sun and the moon is evaluated per vertex (sky_base + sky_fog, encoded) and
//         interpolated: the fragment only writes its colour.
//   CAP   fans of directions around the sun (its 14 deg glow) and the moon (its disc),
//         drawn over the dome: everything per fragment, as the oracle does.

uniform mat4 m_viewproj;
uniform sampler2D u_sky;      // linear RGB, (angle to the sun) x (view elevation), nodes at texel centres
uniform vec2 u_sky_scale;     // (n - 1) / n per axis: node coordinates to texture coordinates
uniform vec2 u_sky_offset;    // 0.5 / n
uniform vec3 u_ground;        // linear, below the horizon
uniform vec3 u_sun_dir;
uniform vec3 u_eye;
uniform float u_fog_beta;
uniform vec3 u_fog_colour;
uniform float u_fog_top;

#include "include/colour.glsl"
#include "include/fog.glsl"

// The sky along the unit direction dir, without the sun and the moon, before the haze.
// The table's texture coordinates of the unit direction dir, c = cos(angle to the sun).
vec2 sky_uv(vec3 dir, float c) {
    vec2 uv = vec2(sqrt(sqrt(max(0.5 - 0.5 * c, 0.0))), sqrt(asin(clamp(dir.y, 0.0, 1.0)) / 1.5707964));
    return uv * u_sky_scale + u_sky_offset;
}

vec3 sky_base(vec3 dir, float c) {
    float up = dir.y;
    vec3 colour = textureLod(u_sky, sky_uv(dir, c), 0.0).rgb;
    if (up < 0.0) {
        colour = mix(colour, u_ground, clamp(-up * 8.0, 0.0, 1.0));
    }
    return colour;
}

vec3 sky_fog(vec3 dir, vec3 colour) {
    float fog = fog_transmittance(u_eye, u_eye + dir * 1.0e7, u_fog_beta, u_fog_top);
    return mix(u_fog_colour, colour, fog);
}

// A direction as a point at infinity, at the far plane (depth 1.0).
vec4 at_infinity(vec3 dir) {
    return (m_viewproj * vec4(dir, 0.0)).xyww;
}

#if defined VERTEX_SHADER

in vec3 in_dir;    // unit view direction (world, y up)

#if defined DOME
out vec3 v_colour;   // sRGB
void main() {
    vec3 dir = normalize(in_dir);
    float c = clamp(dot(dir, u_sun_dir), -1.0, 1.0);
    v_colour = linear_to_srgb(sky_fog(dir, sky_base(dir, c)));
    gl_Position = at_infinity(dir);
}
#else
out vec3 v_dir;    // interpolated perspective-correctly: the pixel's direction, not normalised
void main() {
    v_dir = in_dir;
    gl_Position = at_infinity(in_dir);
}
#endif

#elif defined FRAGMENT_SHADER

out vec4 f_colour;

#if defined DOME
in vec3 v_colour;
void main() {
    f_colour = vec4(v_colour, 1.0);
}
#else
in vec3 v_dir;

uniform vec3 u_sun_colour;    // linear, zero when the sun is down
uniform vec3 u_moon_dir;
uniform vec3 u_moon_colour;   // linear, zero when the moon is down or hidden
uniform vec3 u_moon_towards;  // unit, in the disc plane, towards the sun
uniform vec3 u_moon_across;   // unit, in the disc plane, across
uniform float u_moon_phase;   // illuminated fraction 0..1

const float MOON_COS0 = 0.99998806;   // cos(0.28 deg): the disc (0.52 deg across) with a soft edge
const float MOON_COS1 = 0.99999123;   // cos(0.24 deg)
const float MOON_R = 0.0048869;      // sin(0.28 deg)

void main() {
    vec3 dir = normalize(v_dir);
    float c = clamp(dot(dir, u_sun_dir), -1.0, 1.0);
    vec3 colour = sky_base(dir, c);
    if (dir.y >= 0.0) {
        float disc = smoothstep(0.99996, 0.99999, c);      // ~0.5 deg across
        float glow = pow(max(c, 0.0), 400.0) * 0.25;       // under 5e-6 beyond 14 deg
        colour += u_sun_colour * (disc * 20.0 + glow);
        float cm = dot(dir, u_moon_dir);
        if (cm > MOON_COS0) {                                   // the moon: lit side only
            float s = dot(dir, u_moon_towards) / MOON_R;
            float t = dot(dir, u_moon_across) / MOON_R;
            float lit = float(s > -(2.0 * u_moon_phase - 1.0) * sqrt(max(1.0 - t * t, 0.0)));
            colour += u_moon_colour * smoothstep(MOON_COS0, MOON_COS1, cm) * lit;
        }
    }
    f_colour = vec4(linear_to_srgb(sky_fog(dir, colour)), 1.0);
}
#endif

#endif
