#version 330 core
// Airport light points (simplugin.render.lights; numpy mirror: simplugin.render.lights.
// point_brightness). One GL point per light, size in pixels. Allard's law: the
// illuminance at the eye is E = I * T / d^2, with T the haze transmittance along the sight
// line (include/fog.glsl, the scene's law). A light shows when E is above the eye's
// threshold Et (night 8e-7 lx ... day 1e-3 lx); its brightness on screen is
// log10(E / Et) / u_decades, so a light stays a sharp point of steady size at any range
// until it drops below the threshold. Rotating beacons: a beam cos(az - wt)^n in azimuth.
// Additive blending, depth-tested against the scene, no depth writes.

#if defined VERTEX_SHADER

#include "include/fog.glsl"

in vec3 in_position;
in vec3 in_colour;          // linear RGB
in vec4 in_params;          // intensity cd, size px (at 720 lines), rpm (0: steady), phase rad
in float in_beam_n;         // exponent of a rotating beam

uniform mat4 m_viewproj;
uniform vec3 u_eye;
uniform float u_fog_beta;
uniform float u_fog_top;
uniform float u_threshold_lux;
uniform float u_stage;       // brightness step (1 at night)
uniform float u_decades;     // log10 range from threshold to full brightness
uniform float u_px_scale;    // viewport height / 720
uniform float u_time_s;      // simulation time (rotating beacons)

out vec3 v_colour;
out float v_soft;           // 0 for points of 2 px and less: flat, else a soft edge

void main() {
    vec3 d = in_position - u_eye;
    float dist2 = max(dot(d, d), 1.0);
    float e = in_params.x * u_stage * fog_transmittance(u_eye, in_position, u_fog_beta, u_fog_top) / dist2;
    if (in_params.z > 0.0) {
        float beam = in_params.w + in_params.z * 0.10471976 * u_time_s;   // rpm -> rad/s
        float az = atan(-d.z, -d.x);                                       // towards the eye
        e *= pow(max(cos(az - beam), 0.0), in_beam_n);
    }
    float b = clamp(log(max(e, 1e-30) / u_threshold_lux) / (2.3025851 * u_decades), 0.0, 1.0);
    v_colour = in_colour * b;
    // drawn on the sight line 1% nearer the eye: the same pixel, in front of its own pole
    // or pavement at grazing angles whatever the depth precision
    vec4 clip = m_viewproj * vec4(u_eye + d * 0.99, 1.0);
    gl_Position = b > 0.0 ? clip : vec4(2.0, 2.0, 2.0, 1.0);      // below threshold: culled
    float size = max(in_params.y * u_px_scale * (0.5 + 0.5 * b), 1.0);
    gl_PointSize = size;
    v_soft = clamp((size - 2.0) / 4.0, 0.0, 1.0);
}

#elif defined FRAGMENT_SHADER

#include "include/colour.glsl"

in vec3 v_colour;
in float v_soft;
out vec4 f_colour;

void main() {
    vec2 q = gl_PointCoord * 2.0 - 1.0;
    float r2 = dot(q, q);
    if (r2 > 1.0 && v_soft > 0.0) discard;  // round when big enough to show it
    float core = exp(-2.5 * r2 * v_soft);   // a bright core fading to the edge of the point
    f_colour = vec4(linear_to_srgb(v_colour * core), 1.0);
}

#endif
