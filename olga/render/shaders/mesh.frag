#version 330 core
// Cartoon shading, kept cheap for software rasterisers: a wrapped (half-Lambert) key light with
// a cel-like terminator, saturated shadows, a sky term, a soft rim and a soft-edged highlight
// (no pow; the view direction is taken as eye-space +Z); linear maths, sRGB-encoded output.
in vec3 v_normal;
in vec3 v_base;
flat in vec3 v_specular;      // strength, smoothstep edge start, edge end (on N.H)

uniform vec3 u_light;         // key light direction, eye space, unit, towards the light
uniform vec3 u_half;          // normalize(u_light + (0, 0, 1))

out vec4 frag_color;

const vec3 SHADOW_TINT = vec3(0.44, 0.41, 0.58);
const vec3 KEY_TINT = vec3(1.00, 0.98, 0.95);
const vec3 RIM = vec3(0.16, 0.17, 0.21);

void main() {
    vec3 n = normalize(v_normal);
    if (!gl_FrontFacing) n = -n;            // two-sided parts seen from behind
    vec3 base = v_base;

    float wrap = dot(n, u_light) * 0.5 + 0.5;                 // half-Lambert, 0..1
    float band = smoothstep(0.49, 0.57, wrap);                // a cel-like terminator
    float light = mix(wrap, band, 0.7);
    vec3 shadow = base * (0.62 + 0.38 * base) * SHADOW_TINT;  // darker and more saturated
    vec3 c = mix(shadow, base * KEY_TINT, light) * (0.9 + 0.1 * n.y);  // sky above

    float rim = 1.0 - clamp(n.z, 0.0, 1.0);
    c += RIM * (rim * rim * rim) * (0.4 + 0.6 * band);

    c += v_specular.x * smoothstep(v_specular.y, v_specular.z, dot(n, u_half)) * band;

    // sRGB encoding by a cheap fit of the exact curve: within 1/255 above 0.05, 2/255 above
    // 0.02 (the exact pow costs 10 % more frame time on llvmpipe)
    vec3 s = sqrt(clamp(c, 0.0, 1.0));
    frag_color = vec4(s * (1.138 - 0.138 * s), 1.0);
}
