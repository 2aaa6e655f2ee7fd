#version 330 core
// Outline (inverted hull) and wireframe pass: the mesh pushed out along its screen-space
// normal by u_width pixels (0 for the wireframe), in one flat colour: u_color, or with
// u_shade > 0 that fraction of each vertex's own colour (the outline: a dark shade of the part).
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec4 a_color;    // linear

uniform mat4 u_view;
uniform mat4 u_projection;
uniform vec2 u_viewport;  // pixels
uniform float u_width;    // pixels
uniform vec4 u_color;     // sRGB-encoded
uniform float u_shade;

flat out vec4 v_color;

void main() {
    vec4 clip = u_projection * (u_view * vec4(a_position, 1.0));
    vec3 ne = mat3(u_view) * a_normal;
    vec2 ns = (u_projection * vec4(ne, 0.0)).xy;
    float len = length(ns);
    if (len > 1e-6) {
        clip.xy += (ns / len) * (2.0 * u_width / u_viewport) * clip.w;
    }
    gl_Position = clip;
    if (u_shade > 0.0) {
        vec3 s = sqrt(clamp(a_color.rgb * u_shade, 0.0, 1.0));
        v_color = vec4(s * (1.138 - 0.138 * s), 1.0);
    } else {
        v_color = u_color;
    }
}
