#version 330 core
uniform vec3 u_top;     // sRGB
uniform vec3 u_bottom;  // sRGB
in float v_y;
out vec4 frag_color;
void main() {
    frag_color = vec4(mix(u_bottom, u_top, v_y), 1.0);
}
