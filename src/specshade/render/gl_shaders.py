"""The GL renderer's shader texts: the reflection model of :mod:`specshade.render.shading`
in GLSL, and the vertex and fragment stages around the exported lobe."""

MAX_LIGHTS = 16
GLSL_VERSION = "#version 330 core"

# The reflection model of specshade.render.shading, in GLSL; all vectors in world
# coordinates. {lobe_call} is the exported lobe applied to t (or to the vectors).
REFLECTION_GLSL = """
uniform vec3 ambient;
uniform vec3 diffuse;
uniform vec3 specular;        // k_s times the specular colour
uniform float normalization;  // nu(n)
uniform bool phong_lobe;
uniform bool normalize_energy;
uniform int light_count;
uniform int light_kind[MAX_LIGHTS];        // 0 directional, 1 point
uniform vec3 light_vector[MAX_LIGHTS];     // towards the light, or its position
uniform vec3 light_strength[MAX_LIGHTS];

vec3 reflection_model(vec3 p, vec3 N, vec3 V)
{
    vec3 color = ambient * diffuse;
    for (int i = 0; i < light_count; ++i) {
        vec3 L;
        float falloff;
        if (light_kind[i] == 0) {
            L = light_vector[i];
            falloff = 1.0;
        } else {
            L = light_vector[i] - p;
            float squared = dot(L, L);
            if (!(squared > 0.0)) {
                continue;
            }
            L *= 1.0 / sqrt(squared);
            falloff = 1.0 / squared;
        }
        float n_dot_l = dot(N, L);
        if (!(n_dot_l > 0.0)) {  // the light is behind the surface: neither term
            continue;
        }
        float highlight;
        if (phong_lobe) {
            vec3 R = 2.0 * n_dot_l * N - L;
            float t = 2.0 * n_dot_l * dot(N, V) - dot(L, V);
            highlight = {phong_call};
        } else {
            vec3 H = L + V;
            float length_h = sqrt(dot(H, H));
            // L = -V leaves H undefined; it also puts the light behind a surface facing V.
            float t = length_h > 0.0 ? dot(N, H) / length_h : -1.0;
            highlight = {blinn_call};
        }
        if (normalize_energy) {
            highlight *= normalization * n_dot_l;
        }
        color += falloff * light_strength[i] * (diffuse * n_dot_l + specular * highlight);
    }
    return color;
}

vec3 towards_eye(vec3 p, vec3 N)
{
    vec3 V = eye - p;
    float squared = dot(V, V);
    return squared > 0.0 ? V * (1.0 / sqrt(squared)) : N;
}
"""

VERTEX_SHADER = """{version}
#define MAX_LIGHTS {max_lights}
uniform mat4 world_to_clip;
uniform vec3 eye;
in vec3 position;      // world coordinates
in vec3 normal;        // world coordinates, the vertex's
in vec3 plane_normal;  // world coordinates, the triangle's
in vec3 face_center;   // world coordinates, the triangle's centroid
out vec3 surface_position;
out vec3 surface_normal;
flat out vec3 face_normal;
{color_outputs}
{lobe}
{reflection}
void main()
{{
    gl_Position = world_to_clip * vec4(position, 1.0);
    surface_position = position;
    surface_normal = normal;
    face_normal = plane_normal;
{vertex_shading}
}}
"""

FRAGMENT_SHADER = """{version}
#define MAX_LIGHTS {max_lights}
uniform vec3 eye;
in vec3 surface_position;
in vec3 surface_normal;
flat in vec3 face_normal;
{color_inputs}
layout(location = 0) out vec4 color;
{lobe}
{reflection}
void main()
{{
{fragment_shading}
}}
"""

PHONG_FRAGMENT = """    vec3 N = surface_normal;
    float squared = dot(N, N);
    // Opposite vertex normals cancel: use the triangle's plane.
    N = squared > 1e-30 ? N * (1.0 / sqrt(squared)) : face_normal;
    if (!gl_FrontFacing) {  // the back of a two-sided surface
        N = -N;
    }
    vec3 V = towards_eye(surface_position, N);
    color = vec4(reflection_model(surface_position, N, V), 1.0);"""

GOURAUD_VERTEX = """    vec3 V_front = towards_eye(position, normal);
    vec3 V_back = towards_eye(position, -normal);
    front_color = reflection_model(position, normal, V_front);
    back_color = reflection_model(position, -normal, V_back);"""

FLAT_VERTEX = """    vec3 V_front = towards_eye(face_center, plane_normal);
    vec3 V_back = towards_eye(face_center, -plane_normal);
    front_color = reflection_model(face_center, plane_normal, V_front);
    back_color = reflection_model(face_center, -plane_normal, V_back);"""

COLOR_FRAGMENT = """    color = vec4(gl_FrontFacing ? front_color : back_color, 1.0);"""
