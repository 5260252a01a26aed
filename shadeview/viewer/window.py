"""The GLFW window, kept thin: it turns native callbacks into a few generic calls.

The listener gets ``on_key(name)``, ``on_drag(kind, p0, p1)`` with kind
"orbit", "pan" or "light" (ctrl+left-drag) and points in normalised
coordinates, ``on_scroll(notches, cursor)``,
``on_hover(cursor)`` (a move with no button held, or a click), ``on_resize(fb_width, fb_height)``,
``on_drop(paths)`` and ``on_refresh()``.
Nothing else in the viewer imports glfw.
"""

from __future__ import annotations

import glfw

from shadeview.gpu.context import GLContext, window_context

_NAMED = {
    glfw.KEY_TAB: "TAB", glfw.KEY_ESCAPE: "ESCAPE", glfw.KEY_EQUAL: "+", glfw.KEY_KP_ADD: "+",
    glfw.KEY_MINUS: "-", glfw.KEY_KP_SUBTRACT: "-", glfw.KEY_HOME: "HOME",
}
_UNNAMED = {glfw.KEY_PERIOD: ".", glfw.KEY_KP_DECIMAL: ".",  # when the platform has no layout name for them
            glfw.KEY_LEFT_BRACKET: "[", glfw.KEY_RIGHT_BRACKET: "]", glfw.KEY_KP_0: "0", glfw.KEY_SLASH: "/"}


def key_name(key: int, scancode: int) -> str | None:
    """The layout's name of a key ("g" on QWERTY and AZERTY alike), else GLFW's code."""
    if key in _NAMED:
        return _NAMED[key]
    name = glfw.get_key_name(key, scancode)
    if name:
        return name.upper()
    if glfw.KEY_A <= key <= glfw.KEY_Z or glfw.KEY_0 <= key <= glfw.KEY_9:
        return chr(key)
    return _UNNAMED.get(key)


class Window:
    def __init__(self, width: int, height: int, title: str, listener, *, headless: bool = False):
        self.gl: GLContext = window_context(width, height, title, headless=headless, visible=not headless)
        self.handle = self.gl.window
        self.listener = listener
        self._drag: tuple[str, tuple[float, float]] | None = None
        self._cursor = (0.0, 0.0)  # the last position GLFW reported, in normalised units
        self.title = title
        h = self.handle
        glfw.set_key_callback(h, self.on_glfw_key)
        glfw.set_mouse_button_callback(h, self.on_glfw_mouse_button)
        glfw.set_cursor_pos_callback(h, self.on_glfw_cursor)
        glfw.set_scroll_callback(h, self.on_glfw_scroll)
        glfw.set_framebuffer_size_callback(h, self.on_glfw_framebuffer_size)
        glfw.set_drop_callback(h, self.on_glfw_drop)
        glfw.set_window_refresh_callback(h, lambda _w: listener.on_refresh())

    # --- what the viewer asks of a window --------------------------------------

    @property
    def framebuffer_size(self) -> tuple[int, int]:
        return glfw.get_framebuffer_size(self.handle)

    @property
    def should_close(self) -> bool:
        return bool(glfw.window_should_close(self.handle))

    def wait(self, timeout: float) -> None:
        glfw.wait_events_timeout(timeout)

    def swap(self) -> None:
        glfw.swap_buffers(self.handle)

    def set_title(self, title: str) -> None:
        self.title = title  # GLFW 3.3 cannot read a title back; tests and the HUD read it here
        glfw.set_window_title(self.handle, title)

    def close(self) -> None:
        if self.handle is not None:
            self.gl.release()
            self.handle = None

    # --- GLFW's callbacks: public, so that a test can feed them the events GLFW would -------------

    def _normalised(self, x: float, y: float) -> tuple[float, float]:
        w, h = glfw.get_window_size(self.handle)  # cursor positions are in window, not framebuffer, units
        return 2.0 * x / max(w, 1) - 1.0, 1.0 - 2.0 * y / max(h, 1)

    def on_glfw_key(self, _window, key, scancode, action, mods):
        if key in (glfw.KEY_LEFT_SHIFT, glfw.KEY_RIGHT_SHIFT):
            self._shift = action != glfw.RELEASE  # a drop carries no modifiers: remember Shift here
        if action in (glfw.PRESS, glfw.REPEAT):
            name = key_name(key, scancode)  # "=" counts as "+": they share a key on most layouts
            if name:
                self.listener.on_key(name)

    def on_glfw_mouse_button(self, _window, button, action, mods):
        if action == glfw.PRESS:
            kind = "pan" if button == glfw.MOUSE_BUTTON_RIGHT or mods & glfw.MOD_SHIFT else "orbit"
            if kind == "orbit" and mods & glfw.MOD_CONTROL:
                kind = "light"
            if button in (glfw.MOUSE_BUTTON_LEFT, glfw.MOUSE_BUTTON_RIGHT):
                self._drag = (kind, self._cursor)
            self.listener.on_hover(self._cursor)  # a click picks the inspector's pixel
        elif action == glfw.RELEASE:
            self._drag = None

    def on_glfw_cursor(self, _window, x, y):
        p1 = self._cursor = self._normalised(x, y)
        if self._drag is None:
            self.listener.on_hover(p1)
            return
        kind, p0 = self._drag
        if p1 != p0:
            self.listener.on_drag(kind, p0, p1)
            self._drag = (kind, p1)

    def on_glfw_scroll(self, _window, _dx, dy):
        self.listener.on_scroll(dy, self._cursor)

    def on_glfw_framebuffer_size(self, _window, width, height):
        self.listener.on_resize(width, height)

    def on_glfw_drop(self, _window, paths):
        held = getattr(self, "_shift", False) or any(
            glfw.get_key(self.handle, k) == glfw.PRESS for k in (glfw.KEY_LEFT_SHIFT, glfw.KEY_RIGHT_SHIFT))
        self.listener.on_drop(list(paths), replace=held)
