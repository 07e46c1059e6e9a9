/* test_fmt_where.c: a formats/ report's place as data (struct rt_fmt_err's
 * where, path and text) and protocol/'s data.where and data.message made
 * from it, for names that the sentence alone cannot tell apart (a ": "
 * inside the file name), JSON paths, and reports without a place. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>

#include <jansson.h>

#include "base/rt_err.h"
#include "formats/fmt_common.h"
#include "protocol/rpc.h"

static void expect_where(const struct rt_fmt_err *fe, const char *where,
			 const char *message)
{
	struct rt_rpc_err e = { 0 };
	json_t *w;

	assert_int_equal(rt_rpc_err_fmt(&e, RT_EINPUT, fe), RT_EINPUT);
	assert_string_equal(e.message, fe->msg);
	w = json_object_get(e.data, "where");
	if (where)
		assert_string_equal(json_string_value(w), where);
	else
		assert_null(w);
	assert_string_equal(json_string_value(json_object_get(e.data, "message")),
			    message);
	rt_rpc_err_clear(&e);
}

static void place_is_data(void **state)
{
	struct rt_fmt_err fe = { 0 };

	(void)state;
	rt_fmt_err_set(&fe, "take: 2.csv", 3, 0, "column 's': expected a number");
	assert_string_equal(fe.msg, "take: 2.csv:3: column 's': expected a number");
	assert_string_equal(fe.where, "take: 2.csv:3");
	assert_string_equal(fe.msg + fe.text, "column 's': expected a number");
	expect_where(&fe, "take: 2.csv:3", "column 's': expected a number");

	rt_fmt_err_set(&fe, "a.json", 2, 7, "'}' expected");
	assert_string_equal(fe.where, "a.json:2:7");
	assert_string_equal(fe.path, "");
	expect_where(&fe, "a.json:2:7", "'}' expected");

	rt_fmt_err_set_path(&fe, "params.curves", "$.curves[2].t", "expected a number");
	assert_string_equal(fe.msg, "params.curves: $.curves[2].t: expected a number");
	expect_where(&fe, "params.curves.curves[2].t", "expected a number");

	rt_fmt_err_set_path(&fe, "", "$.curves", "expected an array");
	assert_string_equal(fe.msg, "$.curves: expected an array");
	expect_where(&fe, "$.curves", "expected an array");

	/* No place: the whole sentence is the message. */
	rt_fmt_err_set(&fe, "", 0, 0, "unknown parameter 'x'");
	assert_string_equal(fe.where, "");
	expect_where(&fe, NULL, "unknown parameter 'x'");
}

int main(void)
{
	const struct CMUnitTest tests[] = {
		cmocka_unit_test(place_is_data),
	};

	return cmocka_run_group_tests(tests, NULL, NULL);
}
