#version 330 core
// Outline (inverted hull) and wireframe pass: the mesh pushed out along its screen-space
// normal by u_width pixels (0 for the wireframe), drawn in one flat colour.
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;

uniform mat4 u_view;
uniform mat4 u_projection;
uniform vec2 u_viewport;  // pixels
uniform float u_width;    // pixels

void main() {
    vec4 clip = u_projection * (u_view * vec4(a_position, 1.0));
    vec3 ne = mat3(u_view) * a_normal;
    vec2 ns = (u_projection * vec4(ne, 0.0)).xy;
    float len = length(ns);
    if (len > 1e-6) {
        clip.xy += (ns / len) * (2.0 * u_width / u_viewport) * clip.w;
    }
    gl_Position = clip;
}
