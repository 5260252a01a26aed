#version 330 core
// Viewer text overlay: a screen-space quad made from gl_VertexID, no buffers.
uniform vec4 u_rect;  // x0, y0, x1, y1 in normalised device coordinates
out vec2 v_uv;

void main() {
    vec2 corner = vec2(gl_VertexID & 1, gl_VertexID >> 1);
    v_uv = corner;  // the text image is uploaded bottom row first, as GL expects
    gl_Position = vec4(mix(u_rect.xy, u_rect.zw, corner), 0.0, 1.0);
}
