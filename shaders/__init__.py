"""GLSL sources of shadeview, installed as the package data shadeview.shaders."""
