"""The TactoFind application layer: the ``tactofind`` command line and the benchmark runner.

It sits above both libraries: ``tactofind_envs`` (the simulator) and ``tactofind_policies``
(scripted and learned policies, the touch encoder) never import it.
"""
