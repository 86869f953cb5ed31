#version 430
// Read-back in 8 bits (app/gpu/readback.py): the colour image as PNG and video frames store it, RGB,
// 3 bytes per pixel, rows from the top of the image (the texture's rows run bottom-up), packed tight
// over the whole image: invocation i converts pixels 4i .. 4i + 3 into words 3i .. 3i + 2.
//
// The conversion is app/output/images.py's, operation for operation: clip(c * 255 + 0.5, 0, 255),
// truncated. `precise` keeps the multiply and the add two separately rounded operations (no fused
// multiply-add), and GLSL rounds both correctly, as numpy's float32 arithmetic does: the bytes are
// the CPU's.

layout(local_size_x = 64) in;

layout(rgba32f, binding = 0) uniform readonly image2D uColour;   // the image's colour, rows bottom-up
layout(std430, binding = 4) writeonly buffer Packed { uint packedWords[]; };
uniform ivec2 uSize;           // image width, height in pixels
uniform uint  uRowInvocations; // invocations per row of the dispatch grid

uvec3 rgb8(uint pixel) {
    uint width = uint(uSize.x);
    if (pixel >= width * uint(uSize.y)) return uvec3(0u);   // the tail of the last word
    ivec2 texel = ivec2(int(pixel % width), uSize.y - 1 - int(pixel / width));
    vec3 c = imageLoad(uColour, texel).rgb;
    precise vec3 v = c * 255.0 + 0.5;
    return uvec3(clamp(v, 0.0, 255.0));
}

void main() {
    uint i = gl_GlobalInvocationID.y * uRowInvocations + gl_GlobalInvocationID.x;
    if (4u * i >= uint(uSize.x) * uint(uSize.y)) return;
    uvec3 a = rgb8(4u * i), b = rgb8(4u * i + 1u), c = rgb8(4u * i + 2u), d = rgb8(4u * i + 3u);
    packedWords[3u * i]      = a.r | (a.g << 8) | (a.b << 16) | (b.r << 24);
    packedWords[3u * i + 1u] = b.g | (b.b << 8) | (c.r << 16) | (c.g << 24);
    packedWords[3u * i + 2u] = c.b | (d.r << 8) | (d.g << 16) | (d.b << 24);
}
