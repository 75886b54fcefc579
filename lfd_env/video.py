"""Write frames as a video: MP4 (H.264 via imageio-ffmpeg) or GIF, chosen by the file name."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def write_video(path: str | Path, frames: list[np.ndarray], fps: float = 10.0) -> Path:
    """Write RGB frames (H, W, 3) uint8 to ``path`` (``.mp4`` or ``.gif``).

    Raises:
        ValueError: no frames, or an unsupported suffix.
    """
    import imageio.v2 as imageio

    path = Path(path)
    if not frames:
        raise ValueError(f"no frames to write to {path}")
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix == ".gif":
        imageio.mimsave(path, [np.asarray(f) for f in frames], duration=1.0 / fps, loop=0)
    elif path.suffix == ".mp4":
        with imageio.get_writer(path, fps=fps, codec="libx264", quality=7, macro_block_size=8) as w:
            for f in frames:
                w.append_data(np.asarray(f))
    else:
        raise ValueError(f"video path must end in .mp4 or .gif, got {path.name}")
    return path
