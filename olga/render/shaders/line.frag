#version 330 core
flat in vec4 v_color;  // sRGB-encoded already
out vec4 frag_color;
void main() {
    frag_color = v_color;
}
