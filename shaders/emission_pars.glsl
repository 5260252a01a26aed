// The material's emission E, added to the lit sum before the one clamp:
//   I = E + C*(ambient + diffuse) + specular
// Neither the surface colour nor a light scales it, and every model adds it
// per pixel (it is one constant per object, so where makes no difference).
// Reads HAS_EMISSION (default 0). Provides: vec3 emitted().
#ifndef HAS_EMISSION
#define HAS_EMISSION 0
#endif
#if HAS_EMISSION
uniform vec3 u_emission;
#endif

vec3 emitted() {
#if HAS_EMISSION
    return u_emission;
#else
    return vec3(0.0);
#endif
}
