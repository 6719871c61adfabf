# A tiny SimAff dataset for tests and quick looks: 60 images in 3 groups (one per split).
seed: 0
num_images: 60
group_size: 20
split_ratios: {train: 0.34, val: 0.33, test: 0.33}
width: 160
height: 120
lighting_variants: 2
# Twelve categories keep the object pool (and so the test) small.
categories: [mug, cup, bottle, bowl, plate, book, notebook, pen, laptop, lamp, box, sponge]
max_instances: 2
# At 160x120 a pen across the table covers about 10 pixels.
min_visible_pixels: 10
