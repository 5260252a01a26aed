// Light and material uniforms, declared only for the light types a variant has.
// Reads: NUM_DIR_LIGHTS, NUM_POINT_LIGHTS, NUM_SPOT_LIGHTS, HAS_AMBIENT,
//        HAS_SPECULAR, ATT_* (ATT_RANGE: glTF's range window), SPOT_SMOOTH, SPOT_EXPONENT,
//        SPOT_GLTF (some spot has glTF's falloff), ILLUMINATION (all default to 0).
// Positions are relative to the mesh centre, so float32 keeps its precision
// for a mesh placed far from the world origin.
#pragma once

#ifndef NUM_DIR_LIGHTS
#define NUM_DIR_LIGHTS 0
#endif
#ifndef NUM_POINT_LIGHTS
#define NUM_POINT_LIGHTS 0
#endif
#ifndef NUM_SPOT_LIGHTS
#define NUM_SPOT_LIGHTS 0
#endif
#ifndef HAS_AMBIENT
#define HAS_AMBIENT 0
#endif
#ifndef HAS_SPECULAR
#define HAS_SPECULAR 0
#endif
#ifndef ATT_CONSTANT
#define ATT_CONSTANT 0
#endif
#ifndef ATT_LINEAR
#define ATT_LINEAR 0
#endif
#ifndef ATT_QUADRATIC
#define ATT_QUADRATIC 0
#endif
#ifndef SPOT_SMOOTH
#define SPOT_SMOOTH 0
#endif
#ifndef SPOT_EXPONENT
#define SPOT_EXPONENT 0
#endif
#ifndef ATT_RANGE
#define ATT_RANGE 0
#endif
#ifndef SPOT_GLTF
#define SPOT_GLTF 0
#endif
#ifndef ILLUMINATION
#define ILLUMINATION 0
#endif

#define NUM_DIRECT_LIGHTS (NUM_DIR_LIGHTS + NUM_POINT_LIGHTS + NUM_SPOT_LIGHTS)
#define HAS_ATTENUATION (ATT_CONSTANT + ATT_LINEAR + ATT_QUADRATIC > 0)

#if HAS_AMBIENT
uniform vec3 u_ambient;  // ka * sum of ambient intensities, premultiplied on the host
#endif
#if NUM_DIRECT_LIGHTS > 0 && ILLUMINATION != 2
uniform vec3 u_kd;
#endif
#if HAS_SPECULAR && ILLUMINATION != 2
uniform vec3 u_ks;
uniform float u_shininess;
#endif
#if HAS_SPECULAR || ILLUMINATION == 2
uniform vec3 u_eye;
#endif

#if NUM_DIR_LIGHTS > 0
uniform vec3 u_dir_L[NUM_DIR_LIGHTS];  // unit vector towards the light
uniform vec3 u_dir_I[NUM_DIR_LIGHTS];
#endif

#if NUM_POINT_LIGHTS > 0
uniform vec3 u_point_pos[NUM_POINT_LIGHTS];
uniform vec3 u_point_I[NUM_POINT_LIGHTS];
#if HAS_ATTENUATION
uniform vec3 u_point_att[NUM_POINT_LIGHTS];  // constant, linear, quadratic
#endif
#if ATT_RANGE
uniform float u_point_range[NUM_POINT_LIGHTS];  // 0: no window
#endif
#endif

#if NUM_SPOT_LIGHTS > 0
uniform vec3 u_spot_pos[NUM_SPOT_LIGHTS];
uniform vec3 u_spot_dir[NUM_SPOT_LIGHTS];  // unit axis of the cone
uniform vec3 u_spot_I[NUM_SPOT_LIGHTS];
uniform float u_spot_cos_cutoff[NUM_SPOT_LIGHTS];
#if SPOT_SMOOTH
uniform float u_spot_cos_inner[NUM_SPOT_LIGHTS];
#define SPOT_COS_INNER(i) u_spot_cos_inner[i]
#else
#define SPOT_COS_INNER(i) 0.0
#endif
#if SPOT_EXPONENT
uniform float u_spot_exponent[NUM_SPOT_LIGHTS];
#define SPOT_EXPONENT_OF(i) u_spot_exponent[i]
#else
#define SPOT_EXPONENT_OF(i) 0.0
#endif
#if HAS_ATTENUATION
uniform vec3 u_spot_att[NUM_SPOT_LIGHTS];
#endif
#if ATT_RANGE
uniform float u_spot_range[NUM_SPOT_LIGHTS];
#endif
#if SPOT_GLTF
uniform float u_spot_gltf[NUM_SPOT_LIGHTS];  // 1: this spot's falloff is glTF's, 0: smoothstep
#endif
#endif
