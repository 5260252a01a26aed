#version 330 core
// Viewer text overlay: the Pillow-drawn RGBA image, blended over the frame.
uniform sampler2D u_text;
in vec2 v_uv;
layout(location = 0) out vec4 f_color;

void main() {
    f_color = texture(u_text, v_uv);
}
