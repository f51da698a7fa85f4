"""A contact sheet of a day: a grid of frames with time and label, over a label timeline.

Works on any day folder; a day generated with ``--no-render`` gets the timeline only, and a
recorded day without ``truth/`` shows every frame unlabelled (NO_ACT).
"""

from __future__ import annotations

from pathlib import Path

from PIL import Image, ImageDraw

from pam.day import Day, load_day

_PALETTE = [
    (66, 133, 244),
    (219, 68, 55),
    (244, 180, 0),
    (15, 157, 88),
    (171, 71, 188),
    (0, 172, 193),
    (255, 112, 67),
    (158, 157, 36),
]
NO_ACT_COLOUR = (200, 200, 200)


def label_colours(day: Day) -> dict[str, tuple[int, int, int]]:
    """One RGB colour per class of the day's catalogue (NO_ACT grey)."""
    colours = {t.id: _PALETTE[i % len(_PALETTE)] for i, t in enumerate(day.catalog)}
    colours["NO_ACT"] = NO_ACT_COLOUR
    return colours


def frame_labels(day: Day) -> list[str]:
    """Each frame's label from the day's truth; all NO_ACT for a day without one."""
    if not day.has_truth:
        return ["NO_ACT"] * day.n_frames
    return [fl.label for fl in day.truth.labels]


def contact_sheet(
    path: str | Path,
    out: str | Path | None = None,
    *,
    every: int = 10,
    columns: int = 6,
    thumb_width: int = 320,
) -> Path:
    """Write a PNG of ``path``'s day (one frame each ``every`` frames); returns its path."""
    if every < 1 or columns < 1:
        raise ValueError(f"every and columns must be >= 1, got {every} and {columns}")
    day = load_day(path, check_frames=False)
    out = Path(out) if out else day.path / "contact_sheet.png"
    colours = label_colours(day)
    labels = frame_labels(day)
    thumbs: list[Image.Image] = []
    if day.rendered:
        for i in range(0, day.n_frames, every):
            img = Image.open(day.frame_path(i)).convert("RGB")
            img = img.resize((thumb_width, max(1, round(img.height * thumb_width / img.width))))
            draw = ImageDraw.Draw(img)
            label = labels[i]
            draw.rectangle([0, 0, thumb_width, 16], fill=colours[label])
            draw.text((4, 2), f"{i / day.fps:6.1f}s  frame {i}  {label}", fill=(0, 0, 0))
            thumbs.append(img)
    width = columns * thumb_width
    rows = (len(thumbs) + columns - 1) // columns
    th = thumbs[0].height if thumbs else 0
    strip_h, legend_h = 24, 18
    sheet = Image.new("RGB", (width, rows * th + strip_h + legend_h + 20), (255, 255, 255))
    for k, img in enumerate(thumbs):
        sheet.paste(img, ((k % columns) * thumb_width, (k // columns) * th))
    draw = ImageDraw.Draw(sheet)
    y0 = rows * th + 10
    n = max(1, day.n_frames)
    for i, label in enumerate(labels):
        x0, x1 = round(i * width / n), round((i + 1) * width / n)
        draw.rectangle([x0, y0, max(x0, x1 - 1), y0 + strip_h], fill=colours[label])
    x = 4
    for label, colour in colours.items():
        count = labels.count(label)
        draw.rectangle([x, y0 + strip_h + 4, x + 12, y0 + strip_h + 16], fill=colour)
        text = f"{label} ({count})"
        draw.text((x + 16, y0 + strip_h + 4), text, fill=(0, 0, 0))
        x += 24 + 7 * len(text)
    sheet.save(out)
    return out


def day_video(path: str | Path, out: str | Path, *, speed: float = 4.0) -> Path:
    """Write an MP4 of a rendered day's pair view, ``speed`` times real time, labels overlaid."""
    import cv2
    import numpy as np

    day = load_day(path, check_frames=True)
    if not day.rendered:
        raise ValueError(f"{day.path}: the day has no frames (generated with --no-render)")
    out = Path(out)
    labels = frame_labels(day)
    first = Image.open(day.frame_path(0))
    fps = max(1.0, day.fps * speed)
    writer = cv2.VideoWriter(str(out), cv2.VideoWriter_fourcc(*"mp4v"), fps, first.size)
    try:
        for i in range(day.n_frames):
            img = Image.open(day.frame_path(i)).convert("RGB")
            ImageDraw.Draw(img).text((4, 2), f"{i / day.fps:6.1f}s {labels[i]}", fill=(0, 0, 0))
            writer.write(cv2.cvtColor(np.asarray(img), cv2.COLOR_RGB2BGR))
    finally:
        writer.release()
    return out
