#version 330 core
// Lit mesh pass.  Positions in character space (mm); lighting is done in eye space.
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec4 a_color;     // linear: part colour x vertex colour
layout(location = 3) in vec4 a_overlay;   // editor overlay; alpha 0 = none
layout(location = 4) in vec4 a_material;  // highlight strength, smoothstep edges on N.H

uniform mat4 u_view;
uniform mat4 u_projection;

out vec3 v_normal;            // eye space
out vec3 v_base;              // linear material colour, overlay mixed in
flat out vec3 v_specular;

void main() {
    vec4 p = u_view * vec4(a_position, 1.0);
    v_normal = mat3(u_view) * a_normal;   // the view matrix is a rigid motion
    v_base = mix(a_color.rgb, a_overlay.rgb, a_overlay.a);
    v_specular = a_material.xyz;
    gl_Position = u_projection * p;
}
