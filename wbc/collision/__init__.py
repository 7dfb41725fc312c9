"""The skeleton's geometry: closest points of segments, pair evaluation and repulsion (paper sec. II-B, II-C)."""
