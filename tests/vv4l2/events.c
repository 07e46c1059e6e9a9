/* events.c: V4L2 control events (VIDIOC_SUBSCRIBE_EVENT, DQEVENT), as the
 * V4L2 core gives them to uvcvideo: V4L2_EVENT_CTRL only, an initial
 * event on request (none for a class control), a value event to every
 * other subscriber when a control changes, a flags event when exposure
 * time turns (in)active with auto exposure.
 *
 * Pending events make poll/select report POLLPRI (interpose.c checks
 * vv_fd_has_event before and after the real call). Limits: a poll
 * already blocking is not woken by a new event, and epoll never sees
 * POLLPRI: the native socket cannot carry it (AF_UNIX out-of-band data
 * also raises POLLIN and is discarded by ordinary reads). Per handle at
 * most VV_MAX_EVENTS pending, the oldest dropped, as the core's ring. */
#include <errno.h>
#include <fcntl.h>
#include <string.h>
#include <time.h>

#include "vv4l2.h"

static struct v4l2_event_subscription *sub_find(struct vv_fh *fh,
						uint32_t type, uint32_t id)
{
	for (unsigned i = 0; i < fh->n_subs; i++)
		if (fh->subs[i].type == type && fh->subs[i].id == id)
			return &fh->subs[i];
	return NULL;
}

static void queue_event(struct vv_fh *fh, const struct v4l2_event *ev)
{
	struct v4l2_event *e;
	struct timespec ts;

	if (fh->n_ev == VV_MAX_EVENTS) {
		memmove(fh->evq, fh->evq + 1, --fh->n_ev * sizeof(fh->evq[0]));
	}
	e = &fh->evq[fh->n_ev++];
	*e = *ev;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	e->timestamp = ts;
	e->sequence = fh->ev_seq++;
	pthread_cond_broadcast(&fh->dev->cond);
}

void vv_event_ctrl(struct vv_dev *d, const struct vv_fh *from,
		   const struct v4l2_event *ev)
{
	for (struct vv_fh *fh = d->fhs; fh; fh = fh->next) {
		struct v4l2_event_subscription *s =
			sub_find(fh, V4L2_EVENT_CTRL, ev->id);

		if (!s || (fh == from &&
			   !(s->flags & V4L2_EVENT_SUB_FL_ALLOW_FEEDBACK)))
			continue;
		queue_event(fh, ev);
	}
}

static int subscribe(struct vv_fh *fh, struct v4l2_event_subscription *sub)
{
	struct v4l2_event ev;
	int e;

	if (sub->type != V4L2_EVENT_CTRL)
		return -EINVAL;
	e = vv_ctrl_event_fill(fh->dev, sub->id, V4L2_EVENT_CTRL_CH_VALUE |
			       V4L2_EVENT_CTRL_CH_FLAGS, &ev);
	if (e < 0)
		return e;
	memset(sub->reserved, 0, sizeof(sub->reserved));
	if (sub_find(fh, sub->type, sub->id))
		return 0;
	if (fh->n_subs == VV_MAX_SUBS)
		return -ENOMEM;
	fh->subs[fh->n_subs++] = *sub;
	/* Class controls have no value to announce. */
	if ((sub->flags & V4L2_EVENT_SUB_FL_SEND_INITIAL) &&
	    ev.u.ctrl.type != V4L2_CTRL_TYPE_CTRL_CLASS)
		queue_event(fh, &ev);
	return 0;
}

static void drop_pending(struct vv_fh *fh, uint32_t type, uint32_t id,
			 int all)
{
	unsigned k = 0;

	for (unsigned i = 0; i < fh->n_ev; i++)
		if (!all && !(fh->evq[i].type == type && fh->evq[i].id == id))
			fh->evq[k++] = fh->evq[i];
	fh->n_ev = k;
}

static int unsubscribe(struct vv_fh *fh,
		       const struct v4l2_event_subscription *sub)
{
	if (sub->type == V4L2_EVENT_ALL) {
		fh->n_subs = 0;
		drop_pending(fh, 0, 0, 1);
		return 0;
	}
	for (unsigned i = 0; i < fh->n_subs; i++)
		if (fh->subs[i].type == sub->type && fh->subs[i].id == sub->id) {
			fh->subs[i] = fh->subs[--fh->n_subs];
			drop_pending(fh, sub->type, sub->id, 0);
			break;
		}
	return 0;
}

static int dqevent(struct vv_fh *fh, int fd, struct v4l2_event *ev)
{
	while (!fh->n_ev) {
		if (fh->dev->gone)
			return -ENODEV;
		if (fh->closed)
			return -EBADF;
		if (vv_real.fcntl(fd, F_GETFL) & O_NONBLOCK)
			return -ENOENT;
		pthread_cond_wait(&fh->dev->cond, &vv_lock);
	}
	*ev = fh->evq[0];
	memmove(fh->evq, fh->evq + 1, --fh->n_ev * sizeof(fh->evq[0]));
	ev->pending = fh->n_ev;
	return 0;
}

int vv_ioctl_event(struct vv_fh *fh, int fd, unsigned cmd, void *arg)
{
	switch (cmd) {
	case VIDIOC_SUBSCRIBE_EVENT:
		return subscribe(fh, arg);
	case VIDIOC_UNSUBSCRIBE_EVENT:
		return unsubscribe(fh, arg);
	case VIDIOC_DQEVENT:
		return dqevent(fh, fd, arg);
	}
	return -ENOTTY;
}

int vv_fd_has_event(int fd)
{
	struct vv_fh *fh;
	int r = 0;

	if (fd < 0 || fd >= VV_FD_MAX || !atomic_load(&vv_fds[fd]))
		return 0;
	pthread_mutex_lock(&vv_lock);
	fh = atomic_load(&vv_fds[fd]);
	if (fh && !fh->closed)
		r = fh->n_ev > 0;
	pthread_mutex_unlock(&vv_lock);
	return r;
}
