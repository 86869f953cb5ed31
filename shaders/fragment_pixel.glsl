// Fragment shaders only. Requires: camera.glsl (uImageSize).

// The pixel (i, j) that this fragment shades (framebuffer rows run bottom-up, image rows top-down).
ivec2 fragmentPixel() {
    return ivec2(int(gl_FragCoord.x), uImageSize.y - 1 - int(gl_FragCoord.y));
}
