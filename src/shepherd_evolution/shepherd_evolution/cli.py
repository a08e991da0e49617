"""The ``shepherd`` command-line interface.

Each subcommand lives in its own module ``shepherd_evolution/commands/<name>.py``,
which provides

- ``add_arguments(parser)``: add the subcommand's options to an argparse parser;
- ``run(args) -> int``: do the work and return the exit status (``None`` means 0).

Only commands whose module is present are offered, and only the chosen one is
imported, so ``shepherd --help`` stays fast and one broken command cannot break
the others. The one-line descriptions live here, in ``COMMANDS``.

``main(argv)`` returns the exit status: 0 on success; 2 for a usage error or a
``ShepherdError`` (both reported as one line on stderr); 130 when interrupted.
"""

import argparse
import importlib
import importlib.util
import sys

PROG = 'shepherd'
COMMANDS_PACKAGE = 'shepherd_evolution.commands'

# name -> one-line description, in the order shown by --help.
COMMANDS = {
    'evaluate': 'evaluate a controller on seeded trials and report fitness and success rate',
    'run': 'run one trial through the distributed ROS 2 node system',
    'evolve': 'evolve a controller with CMA-ES',
    'replay': 'republish an MCAP recording with its original timing',
    'record': 'record a live ROS 2 graph to a rosbag2-compatible MCAP file',
    'animate': 'draw a recorded trial as a GIF or MP4 animation',
    'figure': 'regenerate a figure of the paper by name',
    'report': 'build every figure into one folder, our numbers beside the paper statements',
    'fidelity': 'test modelling choices one at a time: Table 1 success and flock compactness',
}


class ArgumentParser(argparse.ArgumentParser):
    """An argparse parser whose errors are one line on stderr and exit status 2."""

    def error(self, message):
        """Report a usage error as ``<prog>: error: <message>`` and exit 2."""
        self.exit(2, f'{self.prog}: error: {_one_line(message)}\n')


def _one_line(text):
    return ' '.join(str(text).split())


def available_commands():
    """Return the names in ``COMMANDS`` whose module is present, in order."""
    names = []
    for name in COMMANDS:
        try:
            spec = importlib.util.find_spec(f'{COMMANDS_PACKAGE}.{name}')
        except ImportError:
            spec = None
        if spec is not None:
            names.append(name)
    return names


def _chosen(argv, names):
    """Return the subcommand named in argv, or None (options before it take no value)."""
    for token in argv:
        if token == '--':
            return None
        if not token.startswith('-'):
            return token if token in names else None
    return None


def _version():
    try:
        from importlib.metadata import version
        return version('shepherd_evolution')
    except Exception:  # any metadata problem just means "unknown"
        return 'unknown'


def build_parser(argv=()):
    """Build the parser; only the command named in ``argv`` gets its full options.

    Returns ``(parser, module)`` where ``module`` is the chosen command's module,
    or None when argv names no available command.
    """
    parser = ArgumentParser(
        prog=PROG,
        description='Shepherding with robots that do not compute: simulate, evaluate, '
                    'evolve and report.',
        epilog=f"Run '{PROG} COMMAND --help' for the options of a command.")
    parser.add_argument('--version', action='version', version=f'%(prog)s {_version()}')
    names = available_commands()
    sub = parser.add_subparsers(dest='command', metavar='COMMAND', title='commands')
    chosen = _chosen(argv, names)
    module = None
    for name in names:
        description = COMMANDS[name]
        command_parser = sub.add_parser(
            name, help=description, description=description[:1].upper() + description[1:] + '.')
        if name == chosen:
            module = importlib.import_module(f'{COMMANDS_PACKAGE}.{name}')
            module.add_arguments(command_parser)
    return parser, module


def main(argv=None):
    """Run the ``shepherd`` CLI and return its exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    command = None
    try:
        try:
            parser, module = build_parser(argv)
        except ModuleNotFoundError as exc:
            command = _chosen(argv, COMMANDS)
            print(f'{PROG} {command}: cannot load this command: {_one_line(exc)}',
                  file=sys.stderr)
            return 2
        try:
            args = parser.parse_args(argv)
            if module is None:
                names = available_commands()
                parser.error('choose a command: ' + ', '.join(names) if names
                             else 'no commands in this build')
        except SystemExit as exc:  # --help, --version and usage errors
            return exc.code if isinstance(exc.code, int) else 2
        command = args.command
        from shepherd_sim.errors import ShepherdError
        try:
            status = module.run(args)
        except ShepherdError as exc:
            print(f'{PROG} {command}: {_one_line(exc)}', file=sys.stderr)
            return 2
        return 0 if status is None else int(status)
    except KeyboardInterrupt:
        where = f'{PROG} {command}' if command else PROG
        print(f'{where}: interrupted', file=sys.stderr)
        return 130


if __name__ == '__main__':
    sys.exit(main())
