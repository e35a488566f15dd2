"""Building object assets offline: the committed set from its seeds, the user's meshes from files.

Needs the ``objects`` extra (``pip install 'tactofind[objects]'``: trimesh, coacd, manifold3d,
rtree, pillow); a module that lacks one of its packages says so by name
(:func:`tactofind_envs.extras.import_extra`). The simulator never imports this package to load
the committed set; only a folder of the user's own meshes (``object_set=FOLDER``) goes through
:func:`tactofind_envs.objects.builder.user.load_user_set`.

- :mod:`~tactofind_envs.objects.builder.plan`: the committed set's plan and the build of one entry;
- :mod:`~tactofind_envs.objects.builder.generators`: the procedural families;
- :mod:`~tactofind_envs.objects.builder.process`: one solid into an asset (visual mesh, convex
  parts, mass, stable poses);
- :mod:`~tactofind_envs.objects.builder.settle`: the drop check of a stable pose on a table;
- :mod:`~tactofind_envs.objects.builder.folder`, :mod:`~tactofind_envs.objects.builder.repair`,
  :mod:`~tactofind_envs.objects.builder.stages`, :mod:`~tactofind_envs.objects.builder.isolate`,
  :mod:`~tactofind_envs.objects.builder.importer`, :mod:`~tactofind_envs.objects.builder.user`:
  importing a folder of user meshes;
- :mod:`~tactofind_envs.objects.builder.report`, :mod:`~tactofind_envs.objects.builder.sheet`:
  the import report and contact sheets;
- :mod:`~tactofind_envs.objects.builder.cli`: ``tactofind objects build|show|import``.
"""
