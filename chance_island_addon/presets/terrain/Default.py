import bpy

settings = bpy.context.scene.chance_island.terrain

settings.extent = 1000.0
settings.height_scale = 120.0
settings.land_seeds = 8
settings.land_passes = 15
settings.land_growth = 0.4
settings.direction_bias = 0.5
settings.margin = 0.1
settings.coast_jitter = 0.8
settings.zoom_growth_passes = 1
settings.mountain_seeds = 3
settings.mountain_passes = 7
settings.mountain_length = 0.35
settings.mountain_growth = 0.6
settings.child_range_chance = 0.04
settings.trend_keep = 0.85
settings.heading_keep = 0.8
settings.smooth_passes = 1
settings.smooth_range = 1.0
settings.lagoon = 0.0
settings.sea_level = 0.0
