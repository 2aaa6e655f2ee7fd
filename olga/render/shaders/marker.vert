#version 330 core
// Editor markers: round points of a fixed size in pixels, drawn over the mesh.
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec4 a_color;
layout(location = 2) in float a_size;

uniform mat4 u_view;
uniform mat4 u_projection;
uniform float u_scale;   // device pixels per logical pixel

out vec4 v_color;

void main() {
    gl_Position = u_projection * (u_view * vec4(a_position, 1.0));
    gl_PointSize = a_size * u_scale;
    v_color = a_color;
}
