"""The plugin window's layout, named once: the C++ window (``shell/SingingBowlUI.cpp``) is built with these
numbers (the generated header's ``SB_UI_*``) and the tests find its parts where they say.

Units are the window's pixels at scale 1 (its default size); the window scales them all with its width
(a host's scale factor, a resize) and keeps its proportions. Boxes are ``(x, y, width, height)`` from the
top left.
"""

#: the default size
WIDTH, HEIGHT = 860, 520
#: the title line: the plugin's name, the bowl, the voices sounding, the rate
HEADER_HEIGHT = 40
#: the bowl seen from above (a square)
VIEW = (16, 48, 340, 340)
#: the output meters: a clip mark (CLIP_HEIGHT high) above each channel's bar
METERS = (372, 48, 56, 340)
METER_BAR_WIDTH, METER_GAP, CLIP_HEIGHT = 20, 6, 18
#: the controls a player reaches for (:data:`singingbowl.synth.plugin.params.PLAYER_CONTROLS`), a row each:
#: the column's box, each row's height, and the bar's box within a row
PLAYER = (444, 48, 400, 0)
PLAYER_ROW = 37
PLAYER_BAR = (118, 10, 140, 12)
#: the other controls, three a row: their first cell's top left, a cell's width and height, the bar within it
MORE = (16, 402)
MORE_CELL = (276, 52)
MORE_BAR = (8, 26, 248, 10)
#: the resize corner (bottom right), its side
CORNER = 16

#: the colours a test samples (8-bit RGB): the view's and a meter's background, a control's filled bar
VIEW_BACKGROUND = (22, 22, 26)
METER_BACKGROUND = (18, 18, 20)
BAR_FILL = (204, 168, 102)  # 0.80, 0.66, 0.40


def header_defines() -> str:
    """The layout as C preprocessor definitions (``SB_UI_*``) for the generated header."""
    rows = [("WIDTH", WIDTH), ("HEIGHT", HEIGHT), ("HEADER", HEADER_HEIGHT),
            ("VIEW_X", VIEW[0]), ("VIEW_Y", VIEW[1]), ("VIEW_SIZE", VIEW[2]),
            ("METER_X", METERS[0]), ("METER_Y", METERS[1]), ("METER_W", METERS[2]), ("METER_H", METERS[3]),
            ("METER_BAR_W", METER_BAR_WIDTH), ("METER_GAP", METER_GAP), ("CLIP_H", CLIP_HEIGHT),
            ("PLAYER_X", PLAYER[0]), ("PLAYER_Y", PLAYER[1]), ("PLAYER_W", PLAYER[2]), ("PLAYER_ROW", PLAYER_ROW),
            ("PLAYER_BAR_X", PLAYER_BAR[0]), ("PLAYER_BAR_Y", PLAYER_BAR[1]), ("PLAYER_BAR_W", PLAYER_BAR[2]),
            ("PLAYER_BAR_H", PLAYER_BAR[3]), ("MORE_X", MORE[0]), ("MORE_Y", MORE[1]), ("MORE_W", MORE_CELL[0]),
            ("MORE_ROW", MORE_CELL[1]), ("MORE_BAR_X", MORE_BAR[0]), ("MORE_BAR_Y", MORE_BAR[1]),
            ("MORE_BAR_W", MORE_BAR[2]), ("MORE_BAR_H", MORE_BAR[3]), ("CORNER", CORNER)]
    rows += [("VIEW_BG", "%d, %d, %d" % VIEW_BACKGROUND), ("METER_BG", "%d, %d, %d" % METER_BACKGROUND),
             ("BAR_FILL", "%d, %d, %d" % BAR_FILL)]
    return "\n".join(f"#define SB_UI_{name} {value}" for name, value in rows)


def control_boxes(parameters) -> dict:
    """Each control's cell and bar, ``{id: (cell, bar)}``, for ``parameters`` (the ids in the table's
    order): where the window draws them at scale 1."""
    from .params import PLAYER_CONTROLS

    boxes, players, others = {}, 0, 0
    for pid in parameters:
        if pid in PLAYER_CONTROLS:
            y = PLAYER[1] + PLAYER_ROW * players
            players += 1
            cell = (PLAYER[0], y, PLAYER[2], PLAYER_ROW - 5)
            bar = (PLAYER[0] + PLAYER_BAR[0], y + PLAYER_BAR[1], PLAYER_BAR[2], PLAYER_BAR[3])
        else:
            x, y = MORE[0] + MORE_CELL[0] * (others % 3), MORE[1] + MORE_CELL[1] * (others // 3)
            others += 1
            cell = (x, y, MORE_CELL[0] - 12, MORE_CELL[1] - 8)
            bar = (x + MORE_BAR[0], y + MORE_BAR[1], MORE_BAR[2], MORE_BAR[3])
        boxes[pid] = (cell, bar)
    return boxes
