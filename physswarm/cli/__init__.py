"""The `physswarm` command: `main` parses and dispatches; one module per subcommand (or per
close group: validate and report, program and twin, plot and panel) adds its parser and holds
its ``cmd_*`` function; `recording` holds run's video and snapshot options, `common` what the
subcommands share."""
