#version 330 core
// Background sky (numpy oracle: simplugin.sky.sky_colour). The colour of each view
// direction comes from the frame's dome table (simplugin.sky.SkyDome at the sun's
// elevation, mixed for the weather on the CPU): one bilinear lookup at
//   u = ((1 - cos(angle to the sun)) / 2) ^ 0.25,   v = sqrt(view elevation / 90 deg),
// both dense where the sky changes fast (at the sun, at the horizon). Below the horizon
// the horizon colour fades to the ground colour. Then the sun disc and its glow, the
// moon disc, and the haze along the view ray through the boundary layer (include/fog.glsl):
// the zenith crosses only the layer, the horizon fades into the fog colour.
// One full-screen triangle, drawn last over the uncovered pixels.

#if defined VERTEX_SHADER

uniform mat4 m_inv_viewproj;
out vec3 v_dir;    // near plane -> far plane through the pixel, not normalised

void main() {
    vec2 p = vec2(float((gl_VertexID & 1) << 2) - 1.0, float((gl_VertexID & 2) << 1) - 1.0);
    vec4 near = m_inv_viewproj * vec4(p, -1.0, 1.0);
    vec4 far = m_inv_viewproj * vec4(p, 1.0, 1.0);
    // Under a perspective projection (off-axis too) w is the same all over the near plane
    // and all over the far plane, so both points, and their difference, are affine in the
    // screen position: dividing here and interpolating is exact, and saves the fragment
    // two divisions and five of its eight inputs.
    v_dir = far.xyz / far.w - near.xyz / near.w;
    gl_Position = vec4(p, 1.0, 1.0);
}

#elif defined FRAGMENT_SHADER

#include "include/colour.glsl"
#include "include/fog.glsl"

in vec3 v_dir;

uniform sampler2D u_sky;      // linear RGB, (angle to the sun) x (view elevation), nodes at texel centres
uniform vec2 u_sky_scale;     // (n - 1) / n per axis: node coordinates to texture coordinates
uniform vec2 u_sky_offset;    // 0.5 / n
uniform vec3 u_ground;        // linear, below the horizon
uniform vec3 u_sun_dir;
uniform vec3 u_sun_colour;    // linear, zero when the sun is down
uniform vec3 u_moon_dir;
uniform vec3 u_moon_colour;   // linear, zero when the moon is down or hidden
uniform vec3 u_moon_towards;  // unit, in the disc plane, towards the sun
uniform vec3 u_moon_across;   // unit, in the disc plane, across
uniform float u_moon_phase;   // illuminated fraction 0..1
uniform vec3 u_eye;
uniform float u_fog_beta;
uniform vec3 u_fog_colour;
uniform float u_fog_top;

out vec4 f_colour;

const float MOON_COS0 = 0.99998806;   // cos(0.28 deg): the disc (0.52 deg across) with a soft edge
const float MOON_COS1 = 0.99999123;   // cos(0.24 deg)
const float MOON_R = 0.0048869;      // sin(0.28 deg)
const float GLOW_COS = 0.97;          // 14 deg: beyond it the glow c^400 is under 5e-6

void main() {
    vec3 dir = normalize(v_dir);
    float up = dir.y;
    float c = clamp(dot(dir, u_sun_dir), -1.0, 1.0);
    vec2 uv = vec2(sqrt(sqrt(max(0.5 - 0.5 * c, 0.0))), sqrt(asin(clamp(up, 0.0, 1.0)) / 1.5707964));
    vec3 colour = texture(u_sky, uv * u_sky_scale + u_sky_offset).rgb;
    if (up >= 0.0) {
        if (c > GLOW_COS) {           // near the sun only (coherent over most blocks)
            float disc = smoothstep(0.99996, 0.99999, c);      // ~0.5 deg across
            float glow = pow(c, 400.0) * 0.25;
            colour += u_sun_colour * (disc * 20.0 + glow);
        }
        float cm = dot(dir, u_moon_dir);
        if (cm > MOON_COS0) {                                   // the moon: lit side only
            float s = dot(dir, u_moon_towards) / MOON_R;
            float t = dot(dir, u_moon_across) / MOON_R;
            float lit = float(s > -(2.0 * u_moon_phase - 1.0) * sqrt(max(1.0 - t * t, 0.0)));
            colour += u_moon_colour * smoothstep(MOON_COS0, MOON_COS1, cm) * lit;
        }
    } else {
        colour = mix(colour, u_ground, clamp(-up * 8.0, 0.0, 1.0));
    }
    float fog = fog_transmittance(u_eye, u_eye + dir * 1.0e7, u_fog_beta, u_fog_top);
    colour = mix(u_fog_colour, colour, fog);
    f_colour = vec4(linear_to_srgb(colour), 1.0);
}

#endif
