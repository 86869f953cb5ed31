"""Float64 CPU mirrors of what the shaders compute: the DEs, the riding test, a march to the surface and to
the light, and float32's precision limits. They share no code with the shaders, so tests and measurements
check the GPU against them; navigation and camera paths use them too. Nothing here imports the GPU."""
