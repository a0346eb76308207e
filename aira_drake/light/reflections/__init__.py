"""Diffuse multi-bounce wall reflections, one concept per module, in build order:

- ``settings``: ReflectionSettings, the discretisation (every field keys the cache);
- ``patches``: the constant-radiosity patches cut from the scene's optical mesh, refined
  near the emitters and across their shadow edges, and the tree that finds the patch
  under a point;
- ``kernels``: the exact point-to-triangle form factor;
- ``radiosity``: direct light on the patches, the transfer matrix, the bounce solve;
- ``gather``: rays from a receiver reading the surface radiance where they land;
- ``octahedral``: the map of directions whose cells are the irradiance volume's bins;
- ``volume``: the irradiance volume, its build and its fast interpolation;
- ``model``: ReflectionModel, which builds and caches all of it and answers queries.

Each module imports only those above it.
"""
