/* flow.cpp: the C++ shim behind flow.h: dense optical flow between
 * consecutive gray images with OpenCV (DIS presets, or the authors'
 * Farneback), reduced per ROI to mean magnitude, vx and vy (up positive),
 * in ROI widths per second (method.md §1).
 *
 * Layout: the caller's image is wrapped in a cv::Mat header (no copy) and
 * the flow runs from the kept previous image to it; then the image is
 * copied into the previous-image buffer (width * height bytes). The flow
 * field (CV_32FC2) and one row of prefix sums (3 * (width + 1) doubles)
 * are allocated in rt_flow_new and reused: after the first pair, nothing
 * of ours is allocated. OpenCV's own, measured with an interposed malloc
 * over real frames: DIS keeps its pyramids in members sized on the first
 * call, but still makes small allocations per pair (ULTRAFAST and FINE
 * ~10, ~25 KB; MEDIUM's variational refinement ~560, ~0.5 MB), all served
 * from the heap without page faults once warm; Farneback allocates
 * megabytes per pair (it is the offline reference, not the live path).
 *
 * DIS and the field: DISOpticalFlow::calc() takes a flow argument that
 * already has the image's size and type as an *initial* flow (temporal
 * propagation). Handing it the reused field would seed every pair with
 * the previous pair's flow, and the first with uninitialized memory (with
 * OpenCV 4.6 that crashed here inside DIS's parallel patch search, as
 * large seeds can: compare opencv/opencv#20185). So the field is
 * released before each call, and DIS re-creates it through a cv::Mat
 * allocator that always hands back the same preallocated buffer: every
 * pair is computed from scratch, and nothing is allocated.
 *
 * Reduction: one pass over the field computes, row by row, prefix sums of
 * |flow|, fx and fy; each ROI then adds its span of each row it covers in
 * O(1), so any number of ROIs costs one pass plus O(rows * ROIs).
 * Costs (docs/benchmarks-vision.md): DIS ULTRAFAST at 320x180 ~0.5 ms,
 * FINE at 256x144 ~4.5 ms, MEDIUM at 320x180 ~4.7 ms; the reduction
 * ~0.1 ms per 60k pixels.
 * Nothing is thrown across the C boundary. */
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <new>
#include <type_traits>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/video/tracking.hpp>

extern "C" {
#include "base/rt_err.h"
#include "vision/flow.h"
}

namespace {

struct roi_px {
	int	x0, x1;		/* columns [x0, x1) */
	int	y0, y1;		/* rows [y0, y1) */
};

std::atomic<bool> threads_chosen(false);

/* A cv::MatAllocator that lends one preallocated buffer to one cv::Mat at
 * a time (its UMatData lives in the allocator too); any other request
 * goes to OpenCV's default allocator. */
class fixed_allocator : public cv::MatAllocator {
public:
	explicit fixed_allocator(size_t bytes)
		: buf_(static_cast<uchar *>(cv::fastMalloc(bytes))), cap_(bytes)
	{
	}
	~fixed_allocator() override
	{
		cv::fastFree(buf_);
	}
	fixed_allocator(const fixed_allocator &) = delete;
	fixed_allocator &operator=(const fixed_allocator &) = delete;

	cv::UMatData *allocate(int dims, const int *sizes, int type, void *data0,
			       size_t *step, cv::AccessFlag flags,
			       cv::UMatUsageFlags usage) const override
	{
		size_t total = CV_ELEM_SIZE(type);

		for (int i = dims - 1; i >= 0; i--)
			total *= (size_t)sizes[i];
		if (data0 || busy_ || total > cap_)
			return cv::Mat::getDefaultAllocator()->allocate(
				dims, sizes, type, data0, step, flags, usage);
		size_t s = CV_ELEM_SIZE(type);

		for (int i = dims - 1; i >= 0 && step; i--) {
			step[i] = s;
			s *= (size_t)sizes[i];
		}
		cv::UMatData *u = new (&slot_) cv::UMatData(this);

		u->data = u->origdata = buf_;
		u->size = total;
		busy_ = true;
		return u;
	}
	bool allocate(cv::UMatData *u, cv::AccessFlag,
		      cv::UMatUsageFlags) const override
	{
		return u != nullptr;
	}
	void deallocate(cv::UMatData *u) const override
	{
		if (!u)
			return;
		u->~UMatData();
		busy_ = false;
	}

private:
	uchar		*buf_;
	size_t		cap_;
	mutable bool	busy_ = false;
	mutable std::aligned_storage<sizeof(cv::UMatData),
				     alignof(cv::UMatData)>::type slot_;
};

int64_t thread_ns()
{
	struct timespec ts;

	clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
	return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

/* Normalized [a, a + len) to whole pixels of a side of n, never empty. */
void to_pixels(double a, double len, int n, int *lo, int *hi)
{
	int l = (int)std::lround(a * n), h = (int)std::lround((a + len) * n);

	l = l < 0 ? 0 : l > n - 1 ? n - 1 : l;
	h = h > n ? n : h;
	if (h <= l)
		h = l + 1;
	*lo = l;
	*hi = h;
}

} /* namespace */

struct rt_flow {
	enum rt_flow_preset	preset = RT_FLOW_DIS_ULTRAFAST;
	int			w = 0;
	int			h = 0;
	cv::Ptr<cv::DISOpticalFlow> dis;	/* null for Farneback */
	cv::Mat			prev;		/* CV_8UC1, owned */
	fixed_allocator		field_mem;	/* before field: outlives it */
	cv::Mat			field;		/* CV_32FC2, in field_mem */
	std::vector<double>	pre;		/* 3 * (w + 1) prefix sums */
	roi_px			roi[RT_FLOW_MAX_ROIS] = {};
	size_t			n_roi = 0;
	bool			have_prev = false;
	int64_t			prev_ts_us = 0;
	bool			profile = false;
	rt_flow_costs		costs = {};

	explicit rt_flow(size_t field_bytes) : field_mem(field_bytes) {}
};

namespace {

void compute_field(rt_flow *f, const cv::Mat &cur)
{
	/* Empty, so DIS takes no initial flow (see the top of the file);
	 * re-created in field_mem. */
	f->field.release();
	if (f->dis)
		f->dis->calc(f->prev, cur, f->field);
	else
		/* The authors' setting: pyr_scale 0.5, 3 levels, window 15,
		 * 3 iterations, poly_n 5, poly_sigma 1.3. */
		cv::calcOpticalFlowFarneback(f->prev, cur, f->field, 0.5, 3,
					     15, 3, 5, 1.3, 0);
}

/* Prefix sums of |flow|, fx, fy along row y: pre[3 * x + c] is the sum
 * over columns [0, x). */
void row_prefix(rt_flow *f, int y)
{
	const float *p = f->field.ptr<float>(y);
	double *pre = f->pre.data();
	double m = 0, sx = 0, sy = 0;

	pre[0] = pre[1] = pre[2] = 0;
	for (int x = 0; x < f->w; x++) {
		float fx = p[2 * x], fy = p[2 * x + 1];

		m += std::sqrt(fx * fx + fy * fy);
		sx += fx;
		sy += fy;
		pre[3 * (x + 1)] = m;
		pre[3 * (x + 1) + 1] = sx;
		pre[3 * (x + 1) + 2] = sy;
	}
}

/* Sums per ROI over the field, then means in ROI widths per second. */
void reduce(rt_flow *f, double dt_s, rt_flow_means *out)
{
	double sum[RT_FLOW_MAX_ROIS][3] = {};

	for (int y = 0; y < f->h; y++) {
		bool needed = false;

		for (size_t i = 0; i < f->n_roi && !needed; i++)
			needed = y >= f->roi[i].y0 && y < f->roi[i].y1;
		if (!needed)
			continue;
		row_prefix(f, y);
		for (size_t i = 0; i < f->n_roi; i++) {
			const roi_px &r = f->roi[i];
			const double *a = &f->pre[3 * (size_t)r.x0];
			const double *b = &f->pre[3 * (size_t)r.x1];

			if (y < r.y0 || y >= r.y1)
				continue;
			for (int c = 0; c < 3; c++)
				sum[i][c] += b[c] - a[c];
		}
	}
	for (size_t i = 0; i < f->n_roi; i++) {
		const roi_px &r = f->roi[i];
		double width = r.x1 - r.x0, area = width * (r.y1 - r.y0);
		/* mean = sum / area; then per second and per ROI width */
		double k = 1.0 / (area * dt_s * width);

		out[i].m = sum[i][0] * k;
		out[i].vx = sum[i][1] * k;
		out[i].vy = -sum[i][2] * k;	/* image rows grow downward */
	}
}

int dis_preset(enum rt_flow_preset p)
{
	switch (p) {
	case RT_FLOW_DIS_ULTRAFAST:
	case RT_FLOW_DIS_FINE:
		return cv::DISOpticalFlow::PRESET_ULTRAFAST;
	case RT_FLOW_DIS_FAST:
		return cv::DISOpticalFlow::PRESET_FAST;
	default:
		return cv::DISOpticalFlow::PRESET_MEDIUM;
	}
}

int setup(rt_flow *f, enum rt_flow_preset preset, const rt_roi *rois,
	  size_t n_rois)
{
	if (!threads_chosen.exchange(true))
		cv::setNumThreads(1);
	if (preset != RT_FLOW_FARNEBACK)
		f->dis = cv::DISOpticalFlow::create(dis_preset(preset));
	/* ULTRAFAST stops its pyramid at level 2 (1/4 of the image): at a
	 * 320-wide analysis size a hand is a few flow pixels and its fast
	 * moves are lost. FINE keeps ULTRAFAST's patches (8 px, stride 4)
	 * and iterations (12) but refines down to level 0. */
	if (preset == RT_FLOW_DIS_FINE)
		f->dis->setFinestScale(0);
	f->prev.create(f->h, f->w, CV_8UC1);
	f->field.allocator = &f->field_mem;
	f->field.create(f->h, f->w, CV_32FC2);
	f->pre.assign(3 * ((size_t)f->w + 1), 0.0);
	f->n_roi = n_rois;
	for (size_t i = 0; i < n_rois; i++) {
		to_pixels(rois[i].x, rois[i].w, f->w, &f->roi[i].x0,
			  &f->roi[i].x1);
		to_pixels(rois[i].y, rois[i].h, f->h, &f->roi[i].y0,
			  &f->roi[i].y1);
	}
	return 0;
}

} /* namespace */

extern "C" size_t rt_flow_default_rois(struct rt_roi *rois)
{
	static const struct rt_roi def[3] = {
		{ "full", 0, 0, 1, 1 },
		{ "left", 0, 0, 0.5, 1 },
		{ "right", 0.5, 0, 0.5, 1 },
	};

	std::memcpy(rois, def, sizeof(def));
	return 3;
}

extern "C" int rt_flow_set_threads(int n) try {
	if (n < 1)
		return -EINVAL;
	threads_chosen = true;
	cv::setNumThreads(n);
	return 0;
} catch (...) {
	return RT_EFLOW;
}

extern "C" const char *rt_flow_opencv_version(void)
{
	return CV_VERSION;
}

extern "C" const char *rt_flow_preset_name(enum rt_flow_preset p)
{
	switch (p) {
	case RT_FLOW_DIS_ULTRAFAST:
		return "ultrafast";
	case RT_FLOW_DIS_FAST:
		return "fast";
	case RT_FLOW_DIS_MEDIUM:
		return "medium";
	case RT_FLOW_FARNEBACK:
		return "farneback";
	case RT_FLOW_DIS_FINE:
		return "fine";
	}
	return nullptr;
}

extern "C" int rt_flow_preset_parse(const char *name, enum rt_flow_preset *ret)
{
	static const enum rt_flow_preset all[] = {
		RT_FLOW_DIS_ULTRAFAST, RT_FLOW_DIS_FAST, RT_FLOW_DIS_MEDIUM,
		RT_FLOW_FARNEBACK, RT_FLOW_DIS_FINE,
	};

	for (enum rt_flow_preset p : all)
		if (name && std::strcmp(name, rt_flow_preset_name(p)) == 0) {
			*ret = p;
			return 0;
		}
	return -EINVAL;
}

extern "C" int rt_roi_check(const struct rt_roi *r)
{
	const double eps = 1e-9;
	size_t n = strnlen(r->name, sizeof(r->name));

	if (n == 0 || n == sizeof(r->name))
		return -EINVAL;
	for (size_t i = 0; i < n; i++) {
		char c = r->name[i];

		if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
		      (c >= '0' && c <= '9') || c == '_' || c == '-'))
			return -EINVAL;
	}
	if (!std::isfinite(r->x) || !std::isfinite(r->y) ||
	    !std::isfinite(r->w) || !std::isfinite(r->h) || r->x < 0 ||
	    r->y < 0 || !(r->w > 0) || !(r->h > 0) || r->x + r->w > 1 + eps ||
	    r->y + r->h > 1 + eps)
		return -EINVAL;
	return 0;
}

extern "C" int rt_flow_new(enum rt_flow_preset preset, uint32_t width,
			   uint32_t height, const struct rt_roi *rois,
			   size_t n_rois, rt_flow **ret) try {
	if (!rt_flow_preset_name(preset) ||
	    width < 16 || height < 16 || width > 16384 || height > 16384 ||
	    !rois || n_rois == 0 || n_rois > RT_FLOW_MAX_ROIS || !ret)
		return -EINVAL;
	for (size_t i = 0; i < n_rois; i++)
		if (rt_roi_check(&rois[i]) < 0)
			return -EINVAL;

	rt_flow *f = new rt_flow((size_t)width * height * 2 * sizeof(float));

	f->preset = preset;
	f->w = (int)width;
	f->h = (int)height;
	try {
		setup(f, preset, rois, n_rois);
	} catch (...) {
		delete f;
		throw;
	}
	*ret = f;
	return 0;
} catch (const std::bad_alloc &) {
	return -ENOMEM;
} catch (...) {
	return RT_EFLOW;
}

extern "C" void rt_flow_free(rt_flow *f)
{
	delete f;
}

extern "C" void rt_flow_reset(rt_flow *f)
{
	f->have_prev = false;
}

extern "C" void rt_flow_set_profiling(rt_flow *f, int on)
{
	f->profile = on != 0;
	f->costs = rt_flow_costs{};
}

extern "C" void rt_flow_last_costs(const rt_flow *f, struct rt_flow_costs *ret)
{
	*ret = f->costs;
}

extern "C" int rt_flow_push(rt_flow *f, const struct rt_gray *img,
			    int64_t ts_us, struct rt_flow_means *ret_means) try {
	if (!f || !img || !img->data || (int)img->width != f->w ||
	    (int)img->height != f->h || !ret_means)
		return -EINVAL;
	if (f->have_prev && ts_us <= f->prev_ts_us)
		return -EINVAL;

	cv::Mat cur(f->h, f->w, CV_8UC1, img->data);	/* no copy */

	if (!f->have_prev) {
		cur.copyTo(f->prev);
		f->have_prev = true;
		f->prev_ts_us = ts_us;
		return 0;
	}

	int64_t t0 = f->profile ? thread_ns() : 0;

	compute_field(f, cur);
	int64_t t1 = f->profile ? thread_ns() : 0;

	reduce(f, (double)(ts_us - f->prev_ts_us) * 1e-6, ret_means);
	if (f->profile)
		f->costs = rt_flow_costs{ t1 - t0, thread_ns() - t1 };
	cur.copyTo(f->prev);	/* same size and type: no reallocation */
	f->prev_ts_us = ts_us;
	return 1;
} catch (const std::bad_alloc &) {
	return -ENOMEM;
} catch (...) {
	return RT_EFLOW;
}
