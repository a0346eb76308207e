"""Diffuse multi-bounce wall reflections, one concept per module, in build order:

- ``settings``: ReflectionSettings, the discretisation (every field keys the cache);
- ``patches``: the constant-radiosity patches cut from the scene's optical mesh;
- ``kernels``: the exact point-to-triangle form factor, the solid angle, the per-patch
  gather factor;
- ``radiosity``: direct light on the patches, the transfer matrix, the bounce solve;
- ``clusters`` and ``octahedral``: the cluster tree with its far field, and the map of
  receiver normals, for the irradiance volume;
- ``volume``: the irradiance volume, its build and its fast gather;
- ``model``: ReflectionModel, which builds and caches all of it and answers queries.

Each module imports only those above it.
"""
