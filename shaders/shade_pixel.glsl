// Pass 3's work for one pixel, shared by shade_pass.frag and shade_pass.comp: colour from pass 2's
// (t, steps, hit, d). Returns RGB and alpha = 1 on the bulb, 0 on the background.
// Requires: camera.glsl, fractal.glsl, march.glsl, shade.glsl, orbit_trap.glsl, srgb.glsl, and
// shadow_bundle_data.glsl with SHADOW_BUNDLES, shadow_group_data.glsl with SHADOW_GROUPS.

vec4 shadePixel(ivec2 pixel, vec4 m) {
    vec3 dir = rayDirection(imagePlane(vec2(pixel) + 0.5));
    if (m.z > 0.5) {
        ShadowHint hint = NO_SHADOW_HINT;
#ifdef SHADOW_BUNDLES
        ShadowBundle fine = shadowBundleOfPixel(pixel, false), coarse = shadowBundleOfPixel(pixel, true);
        hint.start.xy = vec2(fine.start, coarse.start);
        hint.stop.xy = vec2(fine.stop, coarse.stop);
        hint.ratio.xy = vec2(fine.ratio, coarse.ratio);
        hint.alongTheWay = true;
#endif
#ifdef SHADOW_GROUPS
        hint = shadowHintOfGroup(pixel);   // shadow_group_data.glsl
#endif
        real3 p = uEye + m.x * dir;
        vec3 color = shadeHit(p, dir, m.x, int(m.y), m.w, hint);
#ifdef ORBIT_TRAP_COLOUR
        color *= orbitTrapAlbedo(vec3(p));   // float: the trap colour varies on the scale of the bulb
#endif
        color = clamp(color, 0.0, 1.0);
#ifdef SRGB_OUTPUT
        color = linearToSrgb(color);   // the background below is given in display values already
#endif
        return vec4(color, 1.0);
    }
    vec4 color = vec4(background(dir), 0.0);
#if defined(SHADOWS) && defined(DISABLE_MISS_SKIP)
    // benchmarks only: a missed pixel marches light 0's shadow ray too (from where its view ray
    // stopped), to measure what skipping it saves; scaling by 1 - 1e-30 s changes no colour
    // but keeps the compiler from dropping the march
    color.rgb *= 1.0 - 1e-30 * shadowCalc(uEye + m.x * dir, -dir, uAlpha * m.x, NO_SHADOW_HINT);
#endif
    return color;
}
