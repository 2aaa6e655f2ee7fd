#version 330 core
in vec4 v_color;
out vec4 frag_color;

vec3 srgb(vec3 c) {
    c = clamp(c, 0.0, 1.0);
    return mix(12.92 * c, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, c));
}

void main() {
    vec2 d = gl_PointCoord * 2.0 - 1.0;
    float r = length(d);
    if (r > 1.0) discard;
    vec3 c = r > 0.7 ? vec3(0.02) : v_color.rgb;   // a dark ring around the colour
    frag_color = vec4(srgb(c), v_color.a);
}
