#version 330 core
// Cartoon shading: wrapped (half-Lambert) key light softly banded, saturated shadows,
// a soft rim and a soft-edged specular highlight; linear maths, sRGB output.
in vec3 v_normal;
in vec3 v_position;
in vec4 v_color;
in vec4 v_overlay;

uniform vec4 u_color;        // part baseColorFactor, linear
uniform float u_roughness;   // 0 glossy .. 1 matte
uniform vec3 u_light;        // key light direction, eye space, unit, towards the light

out vec4 frag_color;

vec3 srgb(vec3 c) {
    c = clamp(c, 0.0, 1.0);
    return mix(12.92 * c, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, c));
}

void main() {
    vec3 n = normalize(v_normal);
    if (!gl_FrontFacing) n = -n;            // two-sided parts seen from behind
    vec3 v = normalize(-v_position);
    vec3 base = u_color.rgb * v_color.rgb;
    base = mix(base, v_overlay.rgb, v_overlay.a);

    float wrap = dot(n, u_light) * 0.5 + 0.5;                 // half-Lambert, 0..1
    float band = smoothstep(0.38, 0.62, wrap);                // soft terminator
    float light = mix(wrap * wrap, band, 0.55);
    vec3 shadow = base * mix(vec3(1.0), base, 0.35) * vec3(0.46, 0.44, 0.56);
    vec3 lit = base * vec3(1.0, 0.98, 0.94);
    vec3 c = mix(shadow, lit, light);

    float fill = clamp(dot(n, vec3(0.6, -0.2, 0.77)), 0.0, 1.0);   // weak cool fill, right
    c += base * vec3(0.05, 0.06, 0.09) * fill;

    float rim = pow(1.0 - clamp(dot(n, v), 0.0, 1.0), 3.0);
    c += vec3(0.20, 0.21, 0.25) * rim * (0.35 + 0.65 * band);

    float gloss = 1.0 - u_roughness;
    float shininess = mix(8.0, 90.0, gloss);
    float s = pow(clamp(dot(n, normalize(u_light + v)), 0.0, 1.0), shininess);
    c += vec3(smoothstep(0.45, 0.6, s) * 0.28 * gloss * band);

    frag_color = vec4(srgb(c), u_color.a * v_color.a);
}
