"""The core of every analysis: scene loading, media, detections, atomic writes, errors, the driver, the summary."""
