// The per-frame uniforms of the scene program and of the static layer's relight
// (relight.glsl): one uniform block written once a frame (UBO, GL 3.1+;
// simplugin.render.uniforms.frame_block) or the plain uniforms of each program.
#if defined UBO
layout(std140) uniform Frame {
    mat4 m_viewproj;
    vec4 u_eye4;          // xyz: eye; w: fog beta (Koschmieder 3.912 / visibility, per metre)
    vec4 u_sun_dir4;      // xyz: unit, towards the sun; w: Eq. 6 weight of the day colour
    vec4 u_ipa4;          // xyz: Eq. 5 ambient light (linear); w: top of the haze layer, world y
    vec4 u_ipd4;          // xyz: direct sun, diffuse
    vec4 u_ips4;          // xyz: direct sun, specular
    vec4 u_fog_colour4;   // xyz: linear
    vec4 u_moon4;         // xyz: moonlight at night, on ka * mean albedo (simplugin.moon)
};
#define u_eye (u_eye4.xyz)
#define u_fog_beta (u_eye4.w)
#define u_sun_dir (u_sun_dir4.xyz)
#define u_w (u_sun_dir4.w)
#define u_ipa (u_ipa4.xyz)
#define u_fog_top (u_ipa4.w)
#define u_moon_ambient (u_moon4.xyz)
#define u_ipd (u_ipd4.xyz)
#define u_ips (u_ips4.xyz)
#define u_fog_colour (u_fog_colour4.xyz)
#else
uniform mat4 m_viewproj;
uniform vec3 u_eye;
uniform float u_fog_beta;
uniform vec3 u_sun_dir;
uniform float u_w;
uniform vec3 u_ipa;
uniform vec3 u_ipd;
uniform vec3 u_ips;
uniform vec3 u_fog_colour;
uniform float u_fog_top;         // top of the haze layer, world y (include/fog.glsl)
uniform vec3 u_moon_ambient;     // moonlight at night, on ka * mean albedo (simplugin.moon)
#endif
