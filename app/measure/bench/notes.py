"""What bench measures besides the methods, said once for the tables, the JSON and the README."""


#: the skips of issue 3: name, what is skipped, the define that turns the skip off
SKIPS = (
    ("bounding_sphere", "rays outside the bounding sphere cost no DE evaluation", "DISABLE_BOUNDING_SKIP"),
    ("shadow_back_facing", "no shadow ray for surfaces facing away from light 1", "DISABLE_SHADOW_SKIP"),
    ("shadow_missed_pixels", "no shadow ray for missed pixels", "DISABLE_MISS_SKIP"),
    ("black_pixels", "no normal and no shadow ray where the step-count AO is 0 (the view ray used every step)",
     "DISABLE_BLACK_SKIP"),
    ("counters_compiled_out", "features that are off are compiled out (here: the DE counters)",
     "COUNT_DE_EVALUATIONS"),
)


IDLE_NOTE = ("nothing is re-rendered when nothing changed: the viewer draws only when the scene changes "
             "(covered by the viewer's idle test); a benchmark renders on purpose, so it is not timed here")


CLOCKS_NOTE = ("Clocks: GPU = GL timer queries around each pass (\"-\" where the driver's timer is not "
               "trusted: a read of 2^32 ns, as llvmpipe gives for accel's pass 2); wall = perf_counter around "
               "render + glFinish, CPU and driver overhead included. A speed-up or saving compares two "
               "readings of the same clock only.")
