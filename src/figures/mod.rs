//! SVG figures from plain series (knows nothing of vehicles).
