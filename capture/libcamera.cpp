/* libcamera.cpp: the libcamera shim behind capture/libcamera.h (C++17,
 * libcamera 0.0.3 as Debian 12 ships it).
 *
 * Layout: one CameraManager, one acquired camera, one stream configured
 * for MJPEG or YUYV; n_buffers FrameBuffers from a FrameBufferAllocator,
 * each dmabuf mapped read-only once, one Request per buffer. libcamera
 * completes requests on its own thread (on_complete): the frame is copied
 * into a free slot of the ring (capacity n_buffers, plus one slot being
 * filled and one held by the caller, all allocated at open), the request
 * is queued again at once, and rt_libcam_next() hands slots out on the
 * caller's thread, oldest first. A full ring drops its oldest frame.
 *
 * Costs: one memcpy of the frame per completion (about 1 ms for 720p
 * YUYV), a mutex held for a few instructions on each side. Nothing is
 * thrown across the C boundary: every entry point catches. */
#include <sys/mman.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <libcamera/libcamera.h>

#include "capture/libcamera.h"

namespace lc = libcamera;

namespace {

struct Slot {
	std::vector<uint8_t> bytes;
	size_t size = 0;
	int64_t ts_us = 0;
	uint32_t seq = 0;
	uint32_t flags = 0;
};

struct Mapping {
	void *addr = MAP_FAILED;
	size_t len = 0;
};

void say(char *err, size_t n, const char *fmt, ...)
	__attribute__((format(printf, 3, 4)));

void say(char *err, size_t n, const char *fmt, ...)
{
	va_list ap;

	if (!err || !n)
		return;
	va_start(ap, fmt);
	vsnprintf(err, n, fmt, ap);
	va_end(ap);
}

lc::PixelFormat to_lc(enum rt_pixfmt f)
{
	return f == RT_PIX_YUYV ? lc::formats::YUYV : lc::formats::MJPEG;
}

}  // namespace

struct rt_libcam {
	std::unique_ptr<lc::CameraManager> cm;
	std::shared_ptr<lc::Camera> cam;
	bool acquired = false;
	std::unique_ptr<lc::CameraConfiguration> config;
	std::unique_ptr<lc::FrameBufferAllocator> alloc;
	lc::Stream *stream = nullptr;
	std::vector<std::unique_ptr<lc::Request>> requests;
	std::map<int, Mapping> maps;	/* by dmabuf fd */
	rt_libcam_params params{};
	rt_libcam_info info{};
	std::string ignored;		/* controls the camera lacks */

	std::mutex mu;
	std::condition_variable cv;
	std::vector<Slot> slots;
	std::vector<size_t> ring;	/* slot indices, circular */
	size_t head = 0;
	size_t count = 0;
	std::vector<size_t> free_slots;
	long held = -1;
	std::atomic<bool> running{ false };
	std::atomic<bool> gone{ false };
	std::atomic<uint64_t> drops{ 0 };
	std::atomic<int64_t> frame_us{ 0 };	/* reported frame duration */

	~rt_libcam();
	int open(char *err, size_t n);
	int configure(char *err, size_t n);
	int make_buffers(char *err, size_t n);
	lc::ControlList start_controls();
	void on_complete(lc::Request *req);
	void on_disconnect();
	void push(size_t slot);
};

rt_libcam::~rt_libcam()
{
	if (cam) {
		cam->requestCompleted.disconnect(this);
		cam->disconnected.disconnect(this);
		if (running.exchange(false))
			cam->stop();
	}
	requests.clear();
	for (auto &m : maps)
		if (m.second.addr != MAP_FAILED)
			munmap(m.second.addr, m.second.len);
	if (alloc && stream)
		alloc->free(stream);
	alloc.reset();
	if (cam && acquired)
		cam->release();
	cam.reset();
	cm.reset();
}

int rt_libcam::open(char *err, size_t n)
{
	const char *want = params.camera_id ? params.camera_id : "";
	int r;

	cm = std::make_unique<lc::CameraManager>();
	r = cm->start();
	if (r < 0) {
		say(err, n, "libcamera: camera manager did not start: %s",
		    strerror(-r));
		return r;
	}
	info.n_cameras = (unsigned)cm->cameras().size();
	if (info.n_cameras == 0) {
		say(err, n, "libcamera: no camera found (the camera manager lists none)");
		return -ENODEV;
	}
	cam = *want ? cm->get(want) : cm->cameras().front();
	if (!cam) {
		say(err, n, "libcamera: no camera '%s' among %u", want,
		    info.n_cameras);
		return -ENOENT;
	}
	if (cam->acquire() < 0) {
		say(err, n, "libcamera: camera '%s' is in use",
		    cam->id().c_str());
		return -EBUSY;
	}
	acquired = true;
	snprintf(info.id, sizeof(info.id), "%s", cam->id().c_str());
	return configure(err, n);
}

/* The requested format first, the other one if the camera lacks it. */
int rt_libcam::configure(char *err, size_t n)
{
	enum rt_pixfmt order[2] = { params.fmt, params.fmt == RT_PIX_YUYV ?
						RT_PIX_MJPEG : RT_PIX_YUYV };

	for (enum rt_pixfmt f : order) {
		config = cam->generateConfiguration({ lc::StreamRole::VideoRecording });
		if (!config || config->empty())
			break;
		lc::StreamConfiguration &sc = config->at(0);

		sc.pixelFormat = to_lc(f);
		if (params.width && params.height)
			sc.size = lc::Size(params.width, params.height);
		sc.bufferCount = params.n_buffers;
		if (config->validate() == lc::CameraConfiguration::Invalid ||
		    sc.pixelFormat != to_lc(f))
			continue;
		if (cam->configure(config.get()) < 0)
			continue;
		stream = sc.stream();
		info.fmt = f;
		info.width = sc.size.width;
		info.height = sc.size.height;
		info.stride = f == RT_PIX_YUYV ? sc.stride : 0;
		info.fps = params.fps;
		return make_buffers(err, n);
	}
	say(err, n, "libcamera: camera '%s' gives neither MJPEG nor YUYV at %ux%u",
	    info.id, params.width, params.height);
	return -EINVAL;
}

int rt_libcam::make_buffers(char *err, size_t n)
{
	alloc = std::make_unique<lc::FrameBufferAllocator>(cam);
	if (alloc->allocate(stream) < 0) {
		say(err, n, "libcamera: cannot allocate buffers");
		return -ENOMEM;
	}
	for (const std::unique_ptr<lc::FrameBuffer> &fb : alloc->buffers(stream)) {
		size_t total = 0;

		for (const lc::FrameBuffer::Plane &p : fb->planes()) {
			int fd = p.fd.get();

			total += p.length;
			if (maps.count(fd))
				continue;
			Mapping m;
			m.len = (size_t)lseek(fd, 0, SEEK_END);
			m.addr = mmap(nullptr, m.len, PROT_READ, MAP_SHARED, fd, 0);
			if (m.addr == MAP_FAILED) {
				say(err, n, "libcamera: cannot map a buffer: %s",
				    strerror(errno));
				return -errno;
			}
			maps[fd] = m;
		}
		if (total > info.max_frame_size)
			info.max_frame_size = total;
		std::unique_ptr<lc::Request> req = cam->createRequest();
		if (!req || req->addBuffer(stream, fb.get()) < 0) {
			say(err, n, "libcamera: cannot make a request");
			return -ENOMEM;
		}
		requests.push_back(std::move(req));
	}
	size_t cap = requests.size();
	slots.resize(cap + 2);
	for (Slot &s : slots)
		s.bytes.resize(info.max_frame_size);
	ring.assign(cap, 0);
	for (size_t i = 0; i < slots.size(); i++)
		free_slots.push_back(i);
	cam->requestCompleted.connect(this, &rt_libcam::on_complete);
	cam->disconnected.connect(this, &rt_libcam::on_disconnect);
	return 0;
}

/* Frame rate, exposure and focus where the camera has the controls; the
 * names of those it lacks are kept for the caller to warn about. */
lc::ControlList rt_libcam::start_controls()
{
	const lc::ControlInfoMap &have = cam->controls();
	lc::ControlList c(lc::controls::controls);
	auto lacks = [&](const lc::ControlId &id) {
		if (have.count(&id))
			return false;
		ignored += ignored.empty() ? "" : ", ";
		ignored += id.name();
		return true;
	};

	if (params.fps > 0 && !lacks(lc::controls::FrameDurationLimits)) {
		int64_t d = (int64_t)(1e6 / params.fps + 0.5);

		c.set(lc::controls::FrameDurationLimits, { d, d });
	}
	if (params.auto_exposure_off >= 0 && !lacks(lc::controls::AeEnable))
		c.set(lc::controls::AeEnable, params.auto_exposure_off == 0);
	if (params.auto_exposure_off == 1 && params.exposure_max_100us >= 0 &&
	    !lacks(lc::controls::ExposureTime))
		c.set(lc::controls::ExposureTime,
		      (int32_t)(params.exposure_max_100us * 100));
	if (params.focus_lock == 1 && !lacks(lc::controls::AfMode))
		c.set(lc::controls::AfMode, (int32_t)lc::controls::AfModeManual);
	return c;
}

void rt_libcam::push(size_t slot)
{
	std::lock_guard<std::mutex> g(mu);

	if (count == ring.size()) {
		free_slots.push_back(ring[head]);
		head = (head + 1) % ring.size();
		count--;
		drops++;
	}
	ring[(head + count) % ring.size()] = slot;
	count++;
	cv.notify_one();
}

/* On libcamera's thread: copy out, requeue at once, hand over. */
void rt_libcam::on_complete(lc::Request *req)
{
	if (req->status() == lc::Request::RequestCancelled || !running)
		return;
	lc::FrameBuffer *fb = req->findBuffer(stream);
	size_t slot = SIZE_MAX;

	if (fb) {
		std::lock_guard<std::mutex> g(mu);

		if (!free_slots.empty()) {
			slot = free_slots.back();
			free_slots.pop_back();
		}
	}
	if (slot != SIZE_MAX) {
		const lc::FrameMetadata &md = fb->metadata();
		const lc::FrameBuffer::Plane &p = fb->planes()[0];
		auto it = maps.find(p.fd.get());	/* never inserts here */
		Mapping none;
		const Mapping &m = it != maps.end() ? it->second : none;
		Slot &s = slots[slot];
		size_t used = md.planes().empty() ? 0 : md.planes()[0].bytesused;

		if (used > s.bytes.size())
			used = s.bytes.size();
		if (p.offset + used > m.len)
			used = m.len > p.offset ? m.len - p.offset : 0;
		if (used)
			memcpy(s.bytes.data(), (const uint8_t *)m.addr + p.offset,
			       used);
		s.size = used;
		s.ts_us = (int64_t)(md.timestamp / 1000);
		s.seq = md.sequence;
		s.flags = md.status == lc::FrameMetadata::FrameSuccess ?
			  0 : RT_FRAME_ERROR;
		std::optional<int64_t> dur =
			req->metadata().get(lc::controls::FrameDuration);
		if (dur && *dur > 0)
			frame_us = *dur;
		push(slot);
	}
	req->reuse(lc::Request::ReuseBuffers);
	if (running)
		cam->queueRequest(req);
}

void rt_libcam::on_disconnect()
{
	gone = true;
	std::lock_guard<std::mutex> g(mu);
	cv.notify_all();
}

extern "C" int rt_libcam_open(const struct rt_libcam_params *p,
			      rt_libcam **ret, char *err, size_t err_len)
try {
	/* libcamera prints its version (INFO) and, on PCs, that no IPA
	 * module is installed (WARN) at every start: noise for the operator,
	 * who gets our own one-line errors. Those two categories keep their
	 * errors; LIBCAMERA_LOG_LEVELS, when set, decides everything. */
	if (!getenv("LIBCAMERA_LOG_LEVELS")) {
		lc::logSetLevel("Camera", "ERROR");
		lc::logSetLevel("IPAManager", "ERROR");
	}
	std::unique_ptr<rt_libcam> l = std::make_unique<rt_libcam>();

	l->params = *p;
	if (!l->params.n_buffers)
		l->params.n_buffers = 4;
	int r = l->open(err, err_len);
	if (r < 0)
		return r;
	*ret = l.release();
	return 0;
} catch (const std::bad_alloc &) {
	say(err, err_len, "libcamera: out of memory");
	return -ENOMEM;
} catch (...) {
	say(err, err_len, "libcamera: unexpected failure");
	return -EIO;
}

extern "C" void rt_libcam_get_info(const rt_libcam *l,
				   struct rt_libcam_info *ret)
{
	int64_t d = l->frame_us;

	*ret = l->info;
	if (d > 0)
		ret->fps = 1e6 / (double)d;
	snprintf(ret->ignored, sizeof(ret->ignored), "%s", l->ignored.c_str());
}

extern "C" int rt_libcam_start(rt_libcam *l)
try {
	l->ignored.clear();
	lc::ControlList c = l->start_controls();

	{
		std::lock_guard<std::mutex> g(l->mu);

		while (l->count) {
			l->free_slots.push_back(l->ring[l->head]);
			l->head = (l->head + 1) % l->ring.size();
			l->count--;
		}
		/* A frame held across a stop is given back with the rest. */
		if (l->held >= 0)
			l->free_slots.push_back((size_t)l->held);
		l->held = -1;
	}
	if (l->gone)
		return -ENODEV;
	int r = l->cam->start(&c);
	if (r < 0)
		return r;
	l->running = true;
	for (std::unique_ptr<lc::Request> &req : l->requests) {
		req->reuse(lc::Request::ReuseBuffers);
		r = l->cam->queueRequest(req.get());
		if (r < 0) {
			l->running = false;
			l->cam->stop();
			return r;
		}
	}
	return 0;
} catch (...) {
	return -EIO;
}

extern "C" int rt_libcam_stop(rt_libcam *l)
try {
	if (l->running.exchange(false))
		l->cam->stop();
	return 0;
} catch (...) {
	return -EIO;
}

extern "C" int rt_libcam_next(rt_libcam *l, int timeout_ms,
			      struct rt_frame *ret)
try {
	std::unique_lock<std::mutex> g(l->mu);

	if (l->held >= 0)
		return -EBUSY;
	if (!l->running && !l->gone)
		return -EINVAL;
	/* Frames completed before a disconnect are still handed out. */
	l->cv.wait_for(g, std::chrono::milliseconds(timeout_ms),
		       [l] { return l->count > 0 || l->gone; });
	if (!l->count)
		return l->gone ? -ENODEV : -EAGAIN;
	size_t i = l->ring[l->head];
	const Slot &s = l->slots[i];

	l->head = (l->head + 1) % l->ring.size();
	l->count--;
	l->held = (long)i;
	memset(ret, 0, sizeof(*ret));
	ret->data = s.bytes.data();
	ret->size = s.size;
	ret->width = l->info.width;
	ret->height = l->info.height;
	ret->stride = l->info.stride;
	ret->fmt = l->info.fmt;
	ret->ts_us = s.ts_us;
	ret->sequence = s.seq;
	ret->flags = s.flags;
	return 0;
} catch (...) {
	return -EIO;
}

extern "C" void rt_libcam_done(rt_libcam *l)
{
	std::lock_guard<std::mutex> g(l->mu);

	if (l->held >= 0)
		l->free_slots.push_back((size_t)l->held);
	l->held = -1;
}

extern "C" uint64_t rt_libcam_ring_drops(const rt_libcam *l)
{
	return l->drops;
}

extern "C" void rt_libcam_free(rt_libcam *l)
{
	try {
		delete l;
	} catch (...) {
		/* nothing can be done about a failing teardown */
	}
}
