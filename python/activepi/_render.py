"""``render_mode="rgb_array"`` pictures (docs/python.md §7.2): the batting scene seen from above, as
`activepi batting simulate --svg` draws it, and the chain walk as a row of cells. Plain numpy: a
pixel is coloured when its centre lies inside a shape."""

from __future__ import annotations

import numpy as np

SIZE = 400
#: The batting picture spans [-HALF, HALF] m on both axes around the shoulder.
HALF = 1.6

WHITE = (255, 255, 255)
ARM = (40, 80, 160)
BALL = (200, 40, 40)
PIN = (120, 120, 120)


def _grid():
    centres = (np.arange(SIZE) + 0.5) / SIZE * 2 * HALF - HALF
    x, y = np.meshgrid(centres, -centres)  # image rows run down, y runs up
    return x, y


def _capsule(x, y, a, b, radius):
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = b - a
    t = np.clip(((x - a[0]) * d[0] + (y - a[1]) * d[1]) / max(float(d @ d), 1e-12), 0.0, 1.0)
    return (x - a[0] - t * d[0]) ** 2 + (y - a[1] - t * d[1]) ** 2 <= radius**2


def draw_batting(picture: dict) -> np.ndarray:
    """An RGB image (SIZE × SIZE × 3, uint8) of the arm (blue), the ball (red) and the pin (grey, drawn over the ball)."""
    x, y = _grid()
    image = np.empty((SIZE, SIZE, 3), dtype=np.uint8)
    image[:] = WHITE
    arm = picture["arm"]
    for link, radius in enumerate(picture["link_radii"]):
        image[_capsule(x, y, arm[2 * link], arm[2 * link + 1], radius)] = ARM
    bx, by, _, r = picture["ball"]
    image[(x - bx) ** 2 + (y - by) ** 2 <= r**2] = BALL
    # The pin stands under the ball at rest: drawn over it, so that both show.
    px, py, _, width, depth = picture["pin"]
    image[(np.abs(x - px) <= width / 2) & (np.abs(y - py) <= depth / 2)] = PIN
    return image


def draw_chain(state: int, states: int) -> np.ndarray:
    """An RGB image of the chain: one cell per state, the current one red, the rewarding state 7 framed."""
    cell = 40
    image = np.full((cell, cell * states, 3), 255, dtype=np.uint8)
    for s in range(states):
        x0 = s * cell
        image[:, x0, :] = 0
        if s == 6:
            image[[1, -2], x0 : x0 + cell, :] = (40, 160, 40)
        if s == state:
            image[8:-8, x0 + 8 : x0 + cell - 8] = BALL
    image[:, -1, :] = 0
    return image
