// Vertex transform shared by every drawing program. Positions arrive relative
// to the mesh centre; the float64 host folds that offset into u_mvp.
// Reads FLIP_Y (default 0): offscreen frames are drawn upside down so that
// the bottom-up GL readback is already top-down, with no copy.
#ifndef FLIP_Y
#define FLIP_Y 0
#endif

uniform mat4 u_mvp;

vec4 project(vec3 p) {
    vec4 clip = u_mvp * vec4(p, 1.0);
#if FLIP_Y
    clip.y = -clip.y;
#endif
    return clip;
}
