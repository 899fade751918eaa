# The swarm simulator (sim/README.md): the world, and the harness that runs every unit's real
# stack on its device twins. Both link into swarmloc_core's interface for the apps and tests.
add_subdirectory(world)
add_subdirectory(harness)
