"""The desktop viewer: pure state (bindings, orbit camera, toggles) and a thin GLFW window."""
