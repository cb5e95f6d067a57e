"""The ground floor: what every other part speaks in. World keys, a module's face view,
hex geometry, snapshots, the contracts (controller, channel, substrate, observer), metrics
of a snapshot (and metrics.csv's reader), the controller and substrate registries, the
bundled files by name, the one loader of spec files, and plain file and signal helpers.
Nothing here imports from any other part of physswarm."""
