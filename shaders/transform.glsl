// Vertex transform shared by every drawing program. Positions arrive relative
// to their mesh's centre; the float64 host folds the scene's origin into u_mvp.
// Reads FLIP_Y (default 0): offscreen frames are drawn upside down so that
// the bottom-up GL readback is already top-down, with no copy.
// Reads OBJECT_OFFSET (default 0): in a scene of several objects, u_offset
// moves each mesh's positions to the scene's centre, where the lights and the
// eye are given; one object's centre is the scene's, so it needs none.
// Provides: vec3 scene_position(vec3 p) and vec4 project(vec3 p).
#ifndef FLIP_Y
#define FLIP_Y 0
#endif
#ifndef OBJECT_OFFSET
#define OBJECT_OFFSET 0
#endif

uniform mat4 u_mvp;
#if OBJECT_OFFSET
uniform vec3 u_offset;
#endif

vec3 scene_position(vec3 p) {
#if OBJECT_OFFSET
    return p + u_offset;
#else
    return p;
#endif
}

vec4 project(vec3 p) {
    vec4 clip = u_mvp * vec4(scene_position(p), 1.0);
#if FLIP_Y
    clip.y = -clip.y;
#endif
    return clip;
}
