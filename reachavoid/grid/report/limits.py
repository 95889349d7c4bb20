"""How large a grid's pictures get: the region and value pictures are drawn up to this many cells."""

#: winning_region.png is drawn up to this many cells (labels in every cell up to
#: viz._light.LABEL_LIMIT); measured 0.4-0.9 s up to 400 cells and 0.7 s at 4096 (Pillow).
REGION_LIMIT = 4096
