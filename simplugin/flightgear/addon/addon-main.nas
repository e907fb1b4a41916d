# simplugin link: builds checksummed NMEA sentences from FlightGear's properties, once a
# second, into /sim/simplugin/{psimw,psimt,mda}; the generic protocol simplugin.xml sends
# them. FlightGear's generic protocol cannot compute NMEA checksums; this script does.
#
#   $PSIMW,condition,intensity,visibility_m,cloud_cover*hh   (weather)
#   $PSIMT,rate*hh                                           (simulated s per real s, 0 frozen)
#   $WIMDA,inHg,I,bar,B,airC,C,,,RH%,,,,wind_from,T,,M,kn,N,m/s,M*hh
#
# simplugin's tests re-implement this string building in Python from the FORMATS below
# and check that its decoder accepts the result (tests/test_flightgear.py).

var FORMATS = {
    psimw: "PSIMW,%s,%.2f,%.0f,%.2f",
    psimt: "PSIMT,%.3f",
    mda: "WIMDA,%.3f,I,%.4f,B,%.1f,C,,,%.1f,,,,%.1f,T,,M,%.1f,N,%.1f,M",
};
var COVER = {clear: 0.0, few: 0.25, scattered: 0.5, broken: 0.75, overcast: 1.0};
var KNOT_MS = 1852.0 / 3600.0;
var HPA_PER_INHG = 33.8639;

# XOR of two bytes (FlightGear 2018-2020 Nasal has no bitwise operators)
var xor8 = func(a, b) {
    var r = 0;
    var p = 1;
    for (var k = 0; k < 8; k += 1) {
        if (math.mod(a, 2) != math.mod(b, 2)) r += p;
        a = int(a / 2);
        b = int(b / 2);
        p *= 2;
    }
    return r;
}

var checksum = func(body) {
    var c = 0;
    for (var i = 0; i < size(body); i += 1) c = xor8(c, body[i]);
    return sprintf("%02X", c);
}

var sentence = func(body) {
    return "$" ~ body ~ "*" ~ checksum(body);
}

var prop = func(path, fallback) {
    var v = getprop(path);
    return (v == nil) ? fallback : v;
}

var clamp01 = func(x) {
    return (x < 0) ? 0 : ((x > 1) ? 1 : x);
}

var cloud_cover = func() {
    var cover = 0.0;
    for (var i = 0; i < 5; i += 1) {
        var c = getprop("/environment/clouds/layer[" ~ i ~ "]/coverage");
        if (c != nil and contains(COVER, c) and COVER[c] > cover) cover = COVER[c];
    }
    return cover;
}

# condition and intensity, in simplugin's terms (clear, overcast, rain, snow, fog)
var condition = func(vis, rain, snow, cover) {
    if (snow > 0.05) return ["snow", clamp01(snow)];
    if (rain > 0.05) return ["rain", clamp01(rain)];
    if (vis < 1000) return ["fog", clamp01(1 - vis / 1000)];
    if (cover >= 0.75) return ["overcast", 0.0];
    return ["clear", 0.0];
}

# The time of day's rate: the speed-up, plus the time warp's own motion (Ctrl-T / the
# time-warp dialog move /sim/time/warp without touching /sim/speed-up); 0 when frozen.
var last_warp = nil;
var last_real = nil;
var warp_rate = 0.0;

var rate = func() {
    var warp = prop("/sim/time/warp", 0);
    var real = systime();
    if (last_real != nil and real > last_real) warp_rate = (warp - last_warp) / (real - last_real);
    last_warp = warp;
    last_real = real;
    if (prop("/sim/freeze/clock", 0) or prop("/sim/freeze/master", 0)) return 0.0;
    var r = prop("/sim/speed-up", 1.0) + warp_rate;
    return (r < 0) ? 0.0 : r;
}

var update = func() {
    var vis = prop("/environment/visibility-m", 30000);
    var cover = cloud_cover();
    var cond = condition(vis, prop("/environment/rain-norm", 0), prop("/environment/snow-norm", 0), cover);
    var inhg = prop("/environment/pressure-inhg", 29.92);
    var kt = prop("/environment/wind-speed-kt", 0);
    setprop("/sim/simplugin/psimw", sentence(sprintf(FORMATS.psimw, cond[0], cond[1], vis, cover)));
    setprop("/sim/simplugin/psimt", sentence(sprintf(FORMATS.psimt, rate())));
    setprop("/sim/simplugin/mda", sentence(sprintf(FORMATS.mda,
        inhg, inhg * HPA_PER_INHG / 1000.0,
        prop("/environment/temperature-degc", 15),
        prop("/environment/relative-humidity", 50),
        prop("/environment/wind-from-heading-deg", 0),
        kt, kt * KNOT_MS)));
}

var timer = nil;

var main = func(addon) {
    update();
    timer = maketimer(1.0, update);
    timer.simulatedTime = 0;  # real seconds: it keeps sending while the sim is frozen
    timer.start();
    logprint(LOG_INFO, "simplugin link: $PSIMW/$PSIMT/$WIMDA in /sim/simplugin/");
}

var unload = func(addon) {
    if (timer != nil) timer.stop();
}
