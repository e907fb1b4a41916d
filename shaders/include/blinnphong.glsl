// Eq. 5 (Blinn-Phong) of one material m = (ka, kd, ks, n) under the frame's sun, shared by
// the scene program (scene.glsl) and the static layer's relight (relight.glsl), after
// include/frame.glsl. The numpy oracle of the same maths is simplugin/lighting.py.

// ka * Ipa + kd * Ipd * max(L.N, 0); N a unit normal
vec3 diffuse_light(vec4 m, vec3 N) {
    return m.x * u_ipa + m.y * u_ipd * max(dot(u_sun_dir, N), 0.0);
}

// ks * Ips * max(N.H, 0)^n, H halfway between the sun and the eye; to_eye = eye - point
vec3 specular_light(vec4 m, vec3 N, vec3 to_eye) {
    vec3 H = normalize(u_sun_dir + to_eye / length(to_eye));
    return m.z * u_ips * pow(max(dot(N, H), 0.0), m.w);
}
