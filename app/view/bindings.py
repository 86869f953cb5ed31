"""The viewer's controls, one table: glfw key names to actions (`BINDINGS`; the README's control
table is `bindings_markdown()`), and the sizes of the steps the actions take."""

from __future__ import annotations

import math

from app.view.window import glfw


#: key -> (action, what it does). Keys are glfw key names, optionally prefixed "shift+"; "mouse1" is
#: the left button, "wheel" the scroll wheel. The README's control table is `bindings_markdown()`.
BINDINGS: dict[str, tuple[str, str]] = {
    "mouse1": ("rotate", "drag: turn the view the way the mouse goes (yaw about the scene's up, pitch); "
                         "a drag over the window height turns by the field of view"),
    "w": ("forward", "hold: fly forward by speed x frame time x DE(camera) per frame (Eq. 5.3); "
                     "never into the bulb"),
    "up": ("forward", ""),
    "s": ("back", "hold: fly backward (Eq. 5.3)"),
    "down": ("back", ""),
    "a": ("left", "hold: fly sideways to the left (Eq. 5.3)"),
    "left": ("left", ""),
    "d": ("right", "hold: fly sideways to the right (Eq. 5.3)"),
    "right": ("right", ""),
    "q": ("up", "hold: fly up, along the image's up (Eq. 5.3)"),
    "page_up": ("up", ""),
    "z": ("down", "hold: fly down (Eq. 5.3)"),
    "page_down": ("down", ""),
    "comma": ("roll-left", "hold: roll (bank) left about the view direction, 45 degrees per second; the image turns clockwise"),
    "period": ("roll-right", "hold: roll right, 45 degrees per second"),
    "equal": ("zoom+", "zoom in: field of view /1.1 (1 .. 160 degrees); kept while flying"),
    "minus": ("zoom-", "zoom out: field of view x1.1"),
    "wheel": ("speed", "speed factor (Eq. 5.3's translationSpeed) x1.25 per notch up, /1.25 down"),
    "r": ("reset", "camera back to the scene's camera"),
    "m": ("method", "method classic / accel"),
    "b": ("block", "acceleration block size 3 / 5"),
    "h": ("shadows", "shadows on / off"),
    "g": ("look", "look artist / thesis (trap colour, soft shadows, sRGB / the thesis' shading)"),
    "i": ("iterations+", "iterations +1"),
    "shift+i": ("iterations-", "iterations -1"),
    "e": ("alpha+", "alpha x1.5 (coarser, faster)"),
    "shift+e": ("alpha-", "alpha /1.5 (finer)"),
    "t": ("steps+", "max ray steps +10"),
    "shift+t": ("steps-", "max ray steps -10"),
    "p": ("power+", "power +0.5"),
    "shift+p": ("power-", "power -0.5"),
    "l": ("light-orbit+", "light 1 (the shadow caster) 15 degrees around the bulb, about the scene's up"),
    "shift+l": ("light-orbit-", "light 1 15 degrees back around the bulb"),
    "k": ("light-raise", "light 1 10 degrees higher"),
    "shift+k": ("light-lower", "light 1 10 degrees lower"),
    "o": ("auto-orbit", "light 1 orbits on its own (30 degrees per second) on / off"),
    "c": ("capture", "save captures/SCENE-NNN.png, .exr (Z, steps) and .json (the scene); never overwrites"),
    "shift+c": ("capture-window", "save the window as shown (with the panel) to captures/SCENE-window-NNN.png"),
    "tab": ("panel", "on-screen panel (parameters, lights, timings, DE, zoom depth) on / off"),
    "shift+f1": ("help-overlay", "the key table over the image on / off (also the panel's keys button)"),
    "j": ("print-scene", "print the current camera and parameters as a scene file (JSON) to stdout"),
    "v": ("vsync", "vsync on / off"),
    "n": ("keyframe", "append the current view (camera, parameters, lights) to the path file (--path); never "
                      "replaces it"),
    "shift+n": ("play-path", "play the path file in the window (as `mandelbulb animate` times it); again: stop"),
    "f1": ("help", "print this table"),
    "escape": ("quit", "close the window"),
}


#: held moves: (forward, right, up) along the image's axes, and rolls (+1 banks right)
MOTIONS = {"forward": (1, 0, 0), "back": (-1, 0, 0), "left": (0, -1, 0), "right": (0, 1, 0),
           "up": (0, 0, 1), "down": (0, 0, -1)}


ROLLS = {"roll-left": -1, "roll-right": 1}


ROLL_RATE = math.radians(45.0)   # radians per second


ZOOM_FACTOR = 1.1                # field of view /1.1 per zoom+ step


#: parameter steps: (name, operation, amount); values are clamped to the parameter's range
PARAM_STEPS = {"iterations": ("add", 1), "alpha": ("mul", 1.5), "steps": ("add", 10), "power": ("add", 0.5)}


LIGHT_AZIMUTH_STEP = math.radians(15.0)


LIGHT_ELEVATION_STEP = math.radians(10.0)


AUTO_ORBIT_RATE = math.radians(30.0)   # radians per second


WHEEL_FACTOR = 1.25


#: shift+n plays the path with its keyframes on frames of this rate (playback itself follows the clock)
PLAYBACK_FPS = 60.0


#: file polling period, seconds: a save is picked up within two of these (the issue asks for 0.5 s)
POLL_INTERVAL_S = 0.25


#: longest frame time fed to Eq. 5.3, seconds: a stalled frame must not turn into a jump
MAX_FRAME_TIME = 0.1


_KEY_NAMES = {getattr(glfw, n): n[4:].lower() for n in dir(glfw)
              if n.startswith("KEY_") and n not in ("KEY_UNKNOWN", "KEY_LAST")}


def key_name(key: int, mods: int = 0) -> str:
    name = _KEY_NAMES.get(key, f"key{key}")
    return f"shift+{name}" if mods & glfw.MOD_SHIFT else name


def bindings_markdown() -> str:
    """The README's control table: keys of one action share a row."""
    rows = ["| key / mouse | action | what it does |", "|---|---|---|"]
    for keys, action, text in grouped_bindings():
        rows.append(f"| {', '.join(f'`{k}`' for k in keys)} | {action} | {text} |")
    return "\n".join(rows)


def grouped_bindings() -> list[tuple[list[str], str, str]]:
    """(keys, action, description) per action, in table order; an alias's empty text defers to its first key."""
    grouped: dict[str, list[str]] = {}
    for key, (action, _) in BINDINGS.items():
        grouped.setdefault(action, []).append(key)
    return [(keys, action, next(BINDINGS[k][1] for k in keys if BINDINGS[k][1])) for action, keys in grouped.items()]
