/* main.c: retimectl, the command-line tool. This file dispatches the
 * offline subcommands (correspond, retime, plot: no daemon needed) and
 * prints the general help and version; each subcommand lives in
 * cmd_<name>.c, the shared options and pipeline in options.c/pipeline.c.
 * Exit status: 0 ok, 1 input or processing error, 2 usage error. */
#include <stdio.h>
#include <string.h>

#include "base/rt_cleanup.h"
#include "client/retimectl/cli.h"

#ifndef RT_VERSION
#define RT_VERSION "0.1.0"
#endif

struct subcommand {
	const char	*name;
	int		(*run)(int argc, char **argv);
	void		(*help)(void);
	const char	*summary;
};

static const struct subcommand subs[] = {
	{ "correspond", ctl_cmd_correspond, ctl_help_correspond,
	  "match the impulses of two takes" },
	{ "retime", ctl_cmd_retime, ctl_help_retime,
	  "retime animation curves to a new take" },
	{ "plot", ctl_cmd_plot, ctl_help_plot,
	  "draw signals, cost map, ΔE and curves (PNG or SVG)" },
	{ "signal", ctl_cmd_signal, ctl_help_signal,
	  "a video's impulse signals as a signal CSV" },
	/* Against the daemon (cmd_daemon.c, cmd_record.c, cmd_watch.c). */
	{ "status", ctl_cmd_status, ctl_help_status,
	  "the daemon, its camera and the take recording (daemon)" },
	{ "takes", ctl_cmd_takes, ctl_help_takes,
	  "list, show, rename, remove or save the daemon's takes (daemon)" },
	{ "record", ctl_cmd_record, ctl_help_record,
	  "record a take with the daemon's camera (daemon)" },
	{ "import", ctl_cmd_import, ctl_help_import,
	  "make a take from a signal CSV or a video (daemon)" },
	{ "export", ctl_cmd_export, ctl_help_export,
	  "write a take's signals as CSV (daemon)" },
	{ "watch", ctl_cmd_watch, ctl_help_watch,
	  "live meter of the signal and the camera's health (daemon)" },
};

#define N_SUBS RT_ARRAY_SIZE(subs)

static void print_help(void)
{
	printf("Usage: retimectl COMMAND [OPTIONS]\n"
	       "Retimes keyframed animation from gesture videos' impulse signals.\n\n"
	       "Commands (correspond, retime, plot and signal work offline on files:\n"
	       "signal CSVs or videos; correspond and retime also take take ids, and\n"
	       "then ask retimed):\n");
	for (size_t i = 0; i < N_SUBS; i++)
		printf("  %-12s %s\n", subs[i].name, subs[i].summary);
	printf("  %-12s %s\n", "help [CMD]", "this help, a command's help, or 'help params'");
	printf("\nSynopsis:\n"
	       "  retimectl correspond REF NEW [--column NAME] [--rate HZ] [--json]\n"
	       "  retimectl retime --ref REF --new NEW --curves IN.json -o OUT.json\n"
	       "            [--ref-frame-at-t0 F] [--new-frame-at-t0 F] [--regularization W]\n"
	       "            [--channels A,B] [--time-only-handles] [--column NAME] [--rate HZ]\n"
	       "  retimectl plot REF NEW [--curves IN.json ...retime options] -o FILE.png|.svg\n"
	       "  retimectl signal VIDEO [--roi NAME=X,Y,W,H]... [--size WxH] [--preset P] -o OUT.csv\n"
	       "REF and NEW may be videos: --roi, --size, --preset, --frames say how they\n"
	       "are analysed and --column which signal is used (default s).\n"
	       "  retimectl status | takes [show|rm|rename|save ...] | watch   [--json] [--socket PATH]\n"
	       "  retimectl record --role reference|new --name N [--duration S]\n"
	       "  retimectl import FILE --name N --role R;  retimectl export ID -o OUT.csv\n"
	       "correspond, retime and plot also take --param NAME=VALUE (see 'retimectl help params').\n"
	       "\nExit status: 0 ok, 1 input or processing error, 2 usage error.\n"
	       "Formats: docs/formats.md; manual: retimectl(1).\n");
}

static const struct subcommand *find(const char *name)
{
	for (size_t i = 0; i < N_SUBS; i++)
		if (strcmp(subs[i].name, name) == 0)
			return &subs[i];
	return NULL;
}

static int help(int argc, char **argv)
{
	const struct subcommand *s;

	if (argc < 1) {
		print_help();
		return 0;
	}
	if (argc > 1)
		return ctl_usage(NULL, "help takes one command name");
	if (strcmp(argv[0], "params") == 0) {
		ctl_print_params();
		return 0;
	}
	s = find(argv[0]);
	if (!s)
		return ctl_usage(NULL, "no command '%s'", argv[0]);
	s->help();
	return 0;
}

int main(int argc, char **argv)
{
	const struct subcommand *s;

	if (argc < 2)
		return ctl_usage(NULL, "expected a command (correspond, retime, plot)");
	if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h"))
		return help(0, NULL);
	if (!strcmp(argv[1], "--version") || !strcmp(argv[1], "-V")) {
		printf("retimectl %s\n", RT_VERSION);
		return 0;
	}
	if (!strcmp(argv[1], "help"))
		return help(argc - 2, argv + 2);
	s = find(argv[1]);
	if (!s)
		return ctl_usage(NULL, "unknown command '%s'", argv[1]);
	return s->run(argc - 2, argv + 2);
}
