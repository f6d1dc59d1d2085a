# The embedded settlement runtime (laws, state, store, bus). Arrives with the runtime and
# calibrator issues; nothing is built here yet.
