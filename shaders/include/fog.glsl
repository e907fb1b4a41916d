// Haze in a boundary layer (simplugin.weather.fog_path_m / fog_transmittance): extinction
// beta = 3.912 / visibility below the layer top (world y), clear air above. The light
// of a point p reaching the eye keeps exp(-beta * (length of eye -> p inside the layer)).
// Used by the scene (geometry) and by the sky (p = eye + dir * 1e7).
float fog_path(vec3 eye, vec3 p, float top) {
    vec3 d = p - eye;
    float lim = clamp((top - eye.y) / d.y, 0.0, 1.0);   // d.y == 0: +-inf or nan, fixed below
    float inside = d.y > 0.0 ? lim : (d.y < 0.0 ? 1.0 - lim : float(eye.y < top));
    return inside * length(d);
}

float fog_transmittance(vec3 eye, vec3 p, float beta, float top) {
    return exp(-beta * fog_path(eye, p, top));
}
