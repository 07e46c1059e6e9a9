/* fuzz_config.c: libFuzzer target for daemon/config.c, retimed.conf as
 * retimed reads it: our line reader (line numbers, section headers, the
 * line-length cap) in front of inih, the key table, every value parser,
 * the cross-field check and --check-config's printer.
 *
 * The input is the file's content, written to a memfd and loaded by path
 * (/proc/self/fd/N) with rtd_config_load(), as the daemon opens its file.
 * Checks:
 *   - a refusal names FILE:LINE (or FILE: for a file that cannot be read)
 *     and is -EINVAL;
 *   - an accepted file gives a configuration whose printout
 *     (rtd_config_print, config.h: "a valid config file") loads again
 *     and prints the same.
 * Cost: one load, plus a print and a second load when accepted. */
#include <errno.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#include "daemon/config.h"
#include "fuzz/fuzz.h"

static int fd = -1;
static char path[64];

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
	(void)argc;
	(void)argv;
	fd = memfd_create("retimed.conf", MFD_CLOEXEC);
	if (fd < 0)
		abort();
	snprintf(path, sizeof(path), "/proc/self/fd/%d", fd);
	return 0;
}

static void put(const void *data, size_t size)
{
	if (ftruncate(fd, 0) < 0 || pwrite(fd, data, size, 0) != (ssize_t)size)
		abort();
}

/* Defaults that do not depend on the environment, so that a crash
 * replays anywhere. */
static void defaults(struct rtd_config *c)
{
	rtd_config_default(c);
	snprintf(c->state_dir, sizeof(c->state_dir), "/var/lib/retimed");
	snprintf(c->socket_path, sizeof(c->socket_path), "/run/retimed/retimed.sock");
}

static char *print(const struct rtd_config *c, size_t *ret_len)
{
	char *text = NULL;
	FILE *f = open_memstream(&text, ret_len);

	FUZZ_CHECK(f);
	rtd_config_print(c, f);
	FUZZ_CHECK(fclose(f) == 0);
	return text;
}

/* The printout loads back, and prints the same: one configuration, not
 * merely one that loads (the structs may differ where a default is
 * spelled out, e.g. analysis size 0 printed as 320). */
static void check_print(const struct rtd_config *c)
{
	struct rtd_config again;
	char err[1024] = "";
	size_t len, len2;
	char *text = print(c, &len), *text2;

	put(text, len);
	defaults(&again);
	if (rtd_config_load(&again, path, 1, err, sizeof(err)) != 0) {
		fprintf(stderr, "fuzz_config: printout refused: %s\n%s", err, text);
		FUZZ_CHECK(!"the printed configuration loads");
	}
	text2 = print(&again, &len2);
	if (len != len2 || memcmp(text, text2, len)) {
		fprintf(stderr, "fuzz_config: printout loads differently:\n%s\n%s", text, text2);
		FUZZ_CHECK(!"the printed configuration is the same configuration");
	}
	free(text2);
	free(text);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	struct rtd_config c;
	char err[1024] = "";
	int r;

	put(data, size);
	defaults(&c);
	r = rtd_config_load(&c, path, 1, err, sizeof(err));
	if (r != 0) {
		FUZZ_CHECK(r == -EINVAL);
		FUZZ_CHECK(!strncmp(err, path, strlen(path)) &&
			   err[strlen(path)] == ':');
		return 0;
	}
	rtd_config_check(&c, err, sizeof(err));
	check_print(&c);
	return 0;
}
