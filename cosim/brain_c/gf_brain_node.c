/* gf_brain_node -- the brain node without Python: the SNN core (controller_c) on LCM, the "SpiNNaker board".
 *
 *   gf_brain_node --network nest --profile paper --input-mode events --seed 0 --frame-us 5000
 *                 --events-per-frame 1000 --step-us 5000 [--param NAME=VALUE ...] [--record-populations A,B,...]
 *                 [--end-us US] [--lcm-url URL] [--run-id ID] [--config-digest HEX] [--idle-timeout SECONDS]
 *
 * Subscribes to EVENTS_DELAYED, STEP_REQUEST and STEP_ACK; publishes MOTOR, NETWORK_ACTIVITY and STEP_ACK. It
 * plays the part "brain" of the lockstep protocol (cosim/lockstep.py): START publishes the read-out at t = 0
 * as MOTOR seq 0; step k over [t0, t1) waits for the ack of part relay.sensor for step k, then steps the network
 * with the events delivered in [t0, t1) and publishes MOTOR (utime t1) and NETWORK_ACTIVITY.
 *
 * Event delivery and stepping follow cosim.roles.BrainNode and cosim.brains.CoreBrain to the bit:
 *  - an event of a packet stamped u (after the relay) with offset dt is delivered at u + frame period + dt;
 *  - pending events are ordered by delivery time, ties in arrival order (a stable sort);
 *  - an interval holding more events than the input capacity (events per frame x (ceil(step / frame) + 1),
 *    at most the core's queue) is cut on the 0.1 ms grid at the last grid point not after the first event
 *    that does not fit;
 *  - each piece: push its events, advance in chunks of at most 5 ms (the spike record's size), read out;
 *    the interval's output is the last piece's, with the last winner any piece had.
 * Real-time mode (request FREE: utime_start / utime_end are the wall-clock times [us since the epoch] of simulated
 * time 0 and of --end-us): step k is computed once the wall clock has reached its end; an event delivered before
 * the step it reaches (it came late) is fed in at the step's start and counted (beyond the input capacity in
 * that 0.1 ms slot it is dropped and counted). A heartbeat STEP_ACK (step FREE)
 * goes out every 0.1 s; the last one says {"done": true, ...}.
 * Without --run-id it serves every run a master announces, one after another (the network reset in between). */
#define _DEFAULT_SOURCE /* struct timeval for select */
#define _POSIX_C_SOURCE 200809L /* clock_gettime, strdup */
#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/select.h>
#include <time.h>

#include <lcm/lcm.h>

#include "gapfinder/snn.h"
#include "gapfinder_event_packet_t.h"
#include "gapfinder_motor_command_t.h"
#include "gapfinder_network_activity_t.h"
#include "gapfinder_step_ack_t.h"
#include "gapfinder_step_request_t.h"

enum { BN_JOIN = -3, BN_START = -1, BN_STOP = -2, BN_FREE = -4 };
enum { BN_RECORD_CHUNK_US = 5000, BN_POLL_MS = 50, BN_TEXT = 4096, BN_ID = 256, BN_MAX_PARAMS = 64 };
/* Messages a subscription holds while the node is busy (LCM's default, 30, is 0.15 s of camera frames; the same
 * figure as cosim.lcm_bus.QUEUE_CAPACITY). */
enum { BN_QUEUE_CAPACITY = 2000 };
static const double BN_HEARTBEAT_S = 0.1; /* real-time mode: how often the node says where it is */
/* event_packet_t on the wire: header (fingerprint .. dropped) and bytes per event; count follows fingerprint,
 * utime, seq, sensor_id, width and height */
enum { BN_HEADER_BYTES = 38, BN_EVENT_BYTES = 9, BN_COUNT_OFFSET = 8 + 8 + 8 + 2 + 2 + 2 };

static const char *const BN_CH_EVENTS = "EVENTS_DELAYED", *const BN_CH_MOTOR = "MOTOR",
                         *const BN_CH_ACTIVITY = "NETWORK_ACTIVITY", *const BN_CH_REQUEST = "STEP_REQUEST",
                         *const BN_CH_ACK = "STEP_ACK";

/* ---- options ---------------------------------------------------------------------------------------- */
typedef struct bn_options {
    const char *url, *run_id, *digest, *record;
    gf_network network;
    gf_profile profile;
    gf_input_mode input_mode;
    uint64_t seed;
    int64_t frame_us, step_us, events_per_frame, end_us;
    double idle_s;
    const char *param_name[BN_MAX_PARAMS];
    double param_value[BN_MAX_PARAMS];
    int n_params;
} bn_options;

/* ---- pending events: delivery time and arrival index, so that sorting is stable ---------------------- */
typedef struct bn_pending {
    gf_event event;
    int64_t arrival;
    int late; /* real-time mode: 1 = came after its step, moved to this one; 2 = and dropped (over capacity) */
} bn_pending;

typedef struct bn_node {
    const bn_options *opt;
    lcm_t *lcm;
    lcm_subscription_t *sub_events;
    gapfinder_step_request_t_subscription_t *sub_request;
    gapfinder_step_ack_t_subscription_t *sub_ack;
    gf_model *model;
    gf_data *data;
    size_t capacity; /* events per piece */
    int n_pop;
    int *record_pop; /* 1 for the populations whose spikes are published */
    gf_spike *spikes;
    size_t spike_capacity;
    /* this run */
    char run_id[BN_ID], served[BN_ID]; /* this run; the last one served (its late JOINs are not a new run) */
    int joined, stopped;
    int64_t done;                            /* last step acted on (BN_JOIN before START) */
    int64_t req_step, req_t0, req_t1;        /* the latest request */
    int have_req;
    int free_run;                            /* real-time mode requested */
    int64_t free_w0_us, free_w1_us;
    int64_t late_events, late_max_us, late_dropped;
    double late_sum_us;
    int64_t sensor_step;                     /* latest step acked by relay.sensor */
    char sensor_text[BN_TEXT];
    int64_t motor_seq, activity_seq, arrivals, malformed;
    bn_pending *pending;
    size_t n_pending, cap_pending;
    double busy_s, last_heard_s;
    char error[BN_TEXT];
    /* the output of one step */
    gf_event *batch;
    uint32_t *counts_now;
    int64_t *counts;
    gapfinder_network_activity_t activity;
    size_t spike_list_cap; /* of the three spike arrays of `activity` */
} bn_node;

static double bn_now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static void bn_fail(bn_node *n, const char *fmt, ...) {
    if (n->error[0]) return; /* the first failure is the one to report */
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(n->error, sizeof n->error, fmt, ap);
    va_end(ap);
}

static void *bn_grow(void *p, size_t *cap, size_t need, size_t size) {
    if (need <= *cap) return p;
    size_t c = *cap ? *cap : 1024;
    while (c < need) c *= 2;
    void *q = realloc(p, c * size);
    if (!q) {
        fprintf(stderr, "brain node: out of memory\n");
        exit(1);
    }
    *cap = c;
    return q;
}

/* ---- publishing ------------------------------------------------------------------------------------- */
static void bn_ack(bn_node *n, int64_t step, int64_t utime, int32_t status, const char *text) {
    gapfinder_step_ack_t msg = {.run_id = n->run_id, .node = "brain", .step = step, .utime = utime,
                                .status = status, .status_text = (char *)text};
    gapfinder_step_ack_t_publish(n->lcm, BN_CH_ACK, &msg);
}

static void bn_publish_motor(bn_node *n, int64_t utime, const gf_outputs *out) {
    gapfinder_motor_command_t msg = {.utime = utime, .seq = n->motor_seq++, .forward_velocity = out->forward_velocity,
                                     .yaw_rate = out->yaw_rate, .turning = (int8_t)out->turning,
                                     .winner = (int16_t)out->winner, .ofi_rate_hz = out->ofi_rate_hz};
    gapfinder_motor_command_t_publish(n->lcm, BN_CH_MOTOR, &msg);
}

static void bn_join_info(bn_node *n, char *text, size_t size) {
    size_t at = (size_t)snprintf(text, size, "{\"config_digest\": \"%s\", \"host\": \"c/gf_brain_node\", "
                                 "\"populations\": [", n->opt->digest ? n->opt->digest : "");
    for (int p = 0; p < n->n_pop && at < size; ++p)
        at += (size_t)snprintf(text + at, size - at, "%s\"%s\"", p ? ", " : "", gf_population_name(n->model, p));
    if (at < size) at += (size_t)snprintf(text + at, size - at, "], \"sizes\": {");
    for (int p = 0; p < n->n_pop && at < size; ++p)
        at += (size_t)snprintf(text + at, size - at, "%s\"%s\": %d", p ? ", " : "", gf_population_name(n->model, p),
                               gf_population_size(n->model, p));
    if (at < size) snprintf(text + at, size - at, "}}");
}

/* ---- the brain: events of [t0, t1), split under the capacity, stepped in record-sized chunks --------- */
static int bn_by_time(const void *a, const void *b) {
    const bn_pending *x = a, *y = b;
    if (x->event.t_us != y->event.t_us) return x->event.t_us < y->event.t_us ? -1 : 1;
    return (x->arrival > y->arrival) - (x->arrival < y->arrival);
}

static void bn_add_spikes(bn_node *n, int64_t t0) {
    size_t lost = 0, got = gf_recorded_spikes(n->data, &lost);
    if (lost) bn_fail(n, "spike record: %zu spikes beyond the capacity %zu", lost, n->spike_capacity);
    gapfinder_network_activity_t *a = &n->activity;
    for (size_t i = 0; i < got; ++i) {
        const gf_spike *s = &n->spikes[i];
        if (!n->record_pop[s->population]) continue;
        if ((size_t)a->num_spikes == n->spike_list_cap) {
            size_t cap = n->spike_list_cap, need = cap + 1;
            a->spike_population = bn_grow(a->spike_population, &cap, need, sizeof *a->spike_population);
            cap = n->spike_list_cap;
            a->spike_neuron = bn_grow(a->spike_neuron, &cap, need, sizeof *a->spike_neuron);
            cap = n->spike_list_cap;
            a->spike_dt_us = bn_grow(a->spike_dt_us, &cap, need, sizeof *a->spike_dt_us);
            n->spike_list_cap = cap;
        }
        a->spike_population[a->num_spikes] = (int16_t)s->population;
        a->spike_neuron[a->num_spikes] = s->neuron;
        a->spike_dt_us[a->num_spikes] = (int32_t)(s->t_us - t0);
        a->num_spikes++;
    }
    gf_clear_spike_record(n->data);
}

/* Push events [lo, hi) of the sorted pending list, advance from a to b, read out. */
static int bn_piece(bn_node *n, size_t lo, size_t hi, int64_t a, int64_t b, int64_t t0, gf_outputs *out) {
    char msg[GF_MSG_LEN];
    for (size_t i = lo; i < hi; ++i) n->batch[i - lo] = n->pending[i].event;
    if (hi > lo && gf_push_events(n->model, n->data, n->batch, hi - lo, msg, sizeof msg) != GF_OK) {
        bn_fail(n, "gf_push_events at t = %lld us: %s", (long long)a, msg);
        return -1;
    }
    for (int64_t t = a; t < b;) {
        t = t + BN_RECORD_CHUNK_US < b ? t + BN_RECORD_CHUNK_US : b;
        if (gf_advance(n->model, n->data, t) != GF_OK) {
            bn_fail(n, "gf_advance to %lld us failed (network at %lld us)", (long long)t,
                    (long long)gf_time_us(n->data));
            return -1;
        }
        gf_spike_counts(n->model, n->data, n->counts_now);
        for (int p = 0; p < n->n_pop; ++p) n->counts[p] += n->counts_now[p];
        bn_add_spikes(n, t0);
    }
    gf_get_outputs(n->model, n->data, out);
    return 0;
}

static size_t bn_first_at_or_after(const bn_node *n, size_t from, size_t to, int64_t t) {
    while (from < to && n->pending[from].event.t_us < t) ++from; /* sorted: a linear scan from `from` */
    return from;
}

static void bn_step(bn_node *n, int64_t t0, int64_t t1) {
    double began = bn_now_s();
    if (n->n_pending) qsort(n->pending, n->n_pending, sizeof *n->pending, bn_by_time);
    if (n->n_pending && n->pending[0].event.t_us < t0) {
        bn_fail(n, "an event delivered at %lld us reached the brain after the interval that starts at %lld us",
                (long long)n->pending[0].event.t_us, (long long)t0);
        return;
    }
    size_t end = bn_first_at_or_after(n, 0, n->n_pending, t1); /* events of [t0, t1) are [0, end) */
    for (int p = 0; p < n->n_pop; ++p) n->counts[p] = 0;
    n->activity.num_spikes = 0;
    gf_outputs out = {0}, piece_out;
    int32_t winner = -1;
    if (end <= n->capacity) {
        if (bn_piece(n, 0, end, t0, t1, t0, &out)) return;
        winner = out.winner;
    } else {
        size_t lo = 0;
        int64_t start = t0;
        while (start < t1) {
            if (end - lo <= n->capacity) {
                if (bn_piece(n, lo, end, start, t1, t0, &piece_out)) return;
                if (piece_out.winner >= 0) winner = piece_out.winner;
                out = piece_out;
                break;
            }
            int64_t cut = n->pending[lo + n->capacity].event.t_us / GF_STEP_US * GF_STEP_US;
            if (cut <= start) {
                bn_fail(n, "more than %zu events within 0.1 ms at t = %lld us: over the brain's input capacity",
                        n->capacity, (long long)start);
                return;
            }
            size_t hi = bn_first_at_or_after(n, lo, end, cut);
            if (bn_piece(n, lo, hi, start, cut, t0, &piece_out)) return;
            if (piece_out.winner >= 0) winner = piece_out.winner;
            out = piece_out;
            lo = hi;
            start = cut;
        }
    }
    out.winner = winner;
    if (end) memmove(n->pending, n->pending + end, (n->n_pending - end) * sizeof *n->pending);
    n->n_pending -= end;
    n->busy_s += bn_now_s() - began;

    bn_publish_motor(n, t1, &out);
    gapfinder_network_activity_t *a = &n->activity;
    a->utime_start = t0;
    a->utime_end = t1;
    a->seq = n->activity_seq++;
    for (int p = 0; p < n->n_pop; ++p) a->spike_count[p] = (int32_t)n->counts[p];
    gapfinder_network_activity_t_publish(n->lcm, BN_CH_ACTIVITY, a);
}

/* ---- real-time mode ----------------------------------------------------------------------------------- */
static double bn_wall_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static void bn_late_json(const bn_node *n, char *text, size_t size) {
    snprintf(text, size, "{\"dropped\": %lld, \"late\": %lld, \"max_us\": %lld, \"mean_us\": %.9g}",
             (long long)n->late_dropped, (long long)n->late_events, (long long)n->late_max_us,
             n->late_events ? n->late_sum_us / (double)n->late_events : 0.0);
}

/* Events that should have been in an earlier step are fed in at the start of this one, as many as the network
 * takes in one 0.1 ms slot; the rest are dropped, the newest first, and counted. */
static void bn_take_late(bn_node *n, int64_t t0) {
    size_t in_slot = 0;
    for (size_t i = 0; i < n->n_pending; ++i) {
        bn_pending *p = &n->pending[i];
        int64_t *t = &p->event.t_us;
        if (*t < t0) {
            n->late_events++;
            n->late_sum_us += (double)(t0 - *t);
            if (t0 - *t > n->late_max_us) n->late_max_us = t0 - *t;
            *t = t0;
            p->late = 1;
        }
        if (*t < t0 + GF_STEP_US) in_slot++;
    }
    size_t excess = in_slot > n->capacity ? in_slot - n->capacity : 0;
    for (size_t i = n->n_pending; i-- > 0 && excess;) /* the newest late ones go */
        if (n->pending[i].late == 1) {
            n->pending[i].late = 2;
            excess--;
        }
    size_t kept = 0;
    for (size_t i = 0; i < n->n_pending; ++i) {
        bn_pending p = n->pending[i];
        int drop = p.late == 2;
        n->late_dropped += drop;
        p.late = 0;
        if (!drop) n->pending[kept++] = p;
    }
    n->n_pending = kept;
}

/* Wait until wall time `until_s` or one LCM message (handled), whichever comes first. */
static void bn_wait(bn_node *n, double until_s) {
    double left = until_s - bn_wall_s();
    if (left < 0) left = 0;
    int fd = lcm_get_fileno(n->lcm);
    fd_set fds;
    FD_ZERO(&fds);
    FD_SET(fd, &fds);
    struct timeval tv = {.tv_sec = (time_t)left, .tv_usec = (suseconds_t)((left - (double)(time_t)left) * 1e6)};
    if (select(fd + 1, &fds, NULL, NULL, &tv) > 0) lcm_handle(n->lcm);
}

/* One pass of the free-running loop; returns the wall time to wake at. */
static double bn_free_tick(bn_node *n, int *finished, int64_t *reached, double *beat_s) {
    double now = bn_wall_s(), w0 = (double)n->free_w0_us * 1e-6, span = (double)(n->free_w1_us - n->free_w0_us) * 1e-6;
    double end = (double)n->opt->end_us, wake = now + BN_HEARTBEAT_S;
    if (!*finished && now >= w0) {
        double sim = (now - w0) / span * end;
        *reached = sim < end ? (int64_t)sim : n->opt->end_us;
        int64_t k = n->done + 1, t0 = k * n->opt->step_us, t1 = t0 + n->opt->step_us;
        if (t0 >= n->opt->end_us) {
            char late[256], text[512];
            bn_late_json(n, late, sizeof late);
            snprintf(text, sizeof text, "{\"done\": true, \"events_late\": %s}", late);
            bn_ack(n, BN_FREE, *reached, 0, text);
            *finished = 1;
        } else if (*reached >= t1) {
            bn_take_late(n, t0);
            bn_step(n, t0, t1);
            n->done = k;
            wake = now; /* the next step may be due already */
        } else {
            double due = w0 + (double)t1 / end * span;
            if (due < wake) wake = due;
        }
    } else if (!*finished && w0 < wake) {
        wake = w0;
    }
    if (now - *beat_s >= BN_HEARTBEAT_S) {
        bn_ack(n, BN_FREE, *reached, 0, "");
        *beat_s = now;
    }
    return wake;
}

/* ---- LCM handlers ----------------------------------------------------------------------------------- */
static int bn_count_fits(const uint8_t *data, uint32_t size) {
    if (size < BN_HEADER_BYTES) return 0;
    const uint8_t *c = data + BN_COUNT_OFFSET;
    int32_t count = (int32_t)((uint32_t)c[0] << 24 | (uint32_t)c[1] << 16 | (uint32_t)c[2] << 8 | c[3]);
    return count >= 0 && (int64_t)BN_HEADER_BYTES + (int64_t)BN_EVENT_BYTES * count == (int64_t)size;
}

static void bn_on_events(const lcm_recv_buf_t *rbuf, const char *channel, void *user) {
    bn_node *n = user;
    gapfinder_event_packet_t msg;
    memset(&msg, 0, sizeof msg);
    if (!n->joined) return; /* events of another run, or from before this one */
    /* checked before decoding: the generated decoder would trust a negative or oversized count */
    int used = bn_count_fits(rbuf->data, rbuf->data_size)
                   ? gapfinder_event_packet_t_decode(rbuf->data, 0, (int)rbuf->data_size, &msg) : -1;
    if (used != (int)rbuf->data_size) {
        if (used >= 0) gapfinder_event_packet_t_decode_cleanup(&msg);
        if (n->malformed++ == 0)
            fprintf(stderr, "brain node: dropped a malformed packet on %s; further ones are only counted\n", channel);
        return;
    }
    n->pending = bn_grow(n->pending, &n->cap_pending, n->n_pending + (size_t)msg.count, sizeof *n->pending);
    for (int32_t i = 0; i < msg.count; ++i) {
        bn_pending *p = &n->pending[n->n_pending++];
        p->event = (gf_event){.x = msg.x[i], .y = msg.y[i], .polarity = msg.polarity[i],
                              .t_us = msg.utime + n->opt->frame_us + msg.dt_us[i]};
        p->arrival = n->arrivals++;
    }
    gapfinder_event_packet_t_decode_cleanup(&msg);
}

/* The strings of a packet of the typed subscriptions, checked on the raw bytes before the handler reads them: the
 * generated decoder takes any length and never looks for the NUL, so a foreign packet could make strcmp and
 * printf read past a string. `layout` lists the fields after the fingerprint: 's' a string, a digit the size of a
 * fixed field. Each string must lie inside the packet and end with its only NUL. */
static int bn_strings_ok(const lcm_recv_buf_t *rbuf, const char *layout) {
    const uint8_t *d = rbuf->data;
    size_t size = rbuf->data_size, pos = 8;
    if (size < pos) return 0;
    for (const char *f = layout; *f; f++) {
        size_t n = *f == 's' ? 4 : (size_t)(*f - '0');
        if (size - pos < n) return 0;
        if (*f != 's') {
            pos += n;
            continue;
        }
        const uint8_t *b = d + pos;
        int32_t len = (int32_t)((uint32_t)b[0] << 24 | (uint32_t)b[1] << 16 | (uint32_t)b[2] << 8 | b[3]);
        pos += 4;
        if (len < 1 || (size_t)len > size - pos || memchr(d + pos, 0, (size_t)len) != d + pos + len - 1) return 0;
        pos += (size_t)len;
    }
    return 1;
}

static void bn_on_request(const lcm_recv_buf_t *rbuf, const char *channel, const gapfinder_step_request_t *msg,
                          void *user) {
    (void)channel;
    bn_node *n = user;
    if (!bn_strings_ok(rbuf, "s888")) return; /* run_id, step, utime_start, utime_end */
    if (!n->run_id[0]) { /* not in a run: the first JOIN of a run we are allowed to serve */
        if (msg->step != BN_JOIN || (n->opt->run_id && strcmp(n->opt->run_id, msg->run_id) != 0) ||
            !strcmp(n->served, msg->run_id))
            return;
        snprintf(n->run_id, sizeof n->run_id, "%s", msg->run_id);
    }
    if (strcmp(msg->run_id, n->run_id) != 0) return;
    n->last_heard_s = bn_now_s();
    if (msg->step == BN_JOIN) {
        char info[BN_TEXT];
        bn_join_info(n, info, sizeof info);
        n->joined = 1;
        bn_ack(n, BN_JOIN, 0, 0, info);
    } else if (msg->step == BN_STOP) {
        char report[512], late[256], malformed[128] = "";
        bn_late_json(n, late, sizeof late);
        if (n->malformed) snprintf(malformed, sizeof malformed, "\"%s\": %lld", BN_CH_EVENTS, (long long)n->malformed);
        snprintf(report, sizeof report, "{\"busy_s\": %.9g, \"events_late\": %s, \"malformed\": {%s}}",
                 n->busy_s, late, malformed);
        bn_ack(n, BN_STOP, 0, 0, report);
        n->stopped = 1;
    } else if (msg->step == BN_FREE) {
        if (!n->free_run) {
            n->free_w0_us = msg->utime_start;
            n->free_w1_us = msg->utime_end;
        }
        n->free_run = 1;
    } else {
        n->req_step = msg->step;
        n->req_t0 = msg->utime_start;
        n->req_t1 = msg->utime_end;
        n->have_req = 1;
    }
}

static void bn_on_ack(const lcm_recv_buf_t *rbuf, const char *channel, const gapfinder_step_ack_t *msg,
                      void *user) {
    (void)channel;
    bn_node *n = user;
    if (!bn_strings_ok(rbuf, "ss884s")) return; /* run_id, node, step, utime, status, status_text */
    if (!n->run_id[0] || strcmp(msg->run_id, n->run_id) != 0 || strcmp(msg->node, "relay.sensor") != 0) return;
    n->sensor_step = msg->step;
    snprintf(n->sensor_text, sizeof n->sensor_text, "%s", msg->status_text);
}

/* Act on the latest request when its turn has come; 1 if something was done. */
static int bn_act(bn_node *n) {
    if (!n->have_req) return 0;
    int64_t k = n->req_step;
    if (k == BN_START && n->done == BN_JOIN) {
        gf_outputs out;
        gf_get_outputs(n->model, n->data, &out);
        bn_publish_motor(n, 0, &out);
        n->done = BN_START;
        bn_ack(n, BN_START, 0, 0, "");
        return 1;
    }
    if (k != n->done + 1 || k < 0 || n->sensor_step != k) return 0;
    if (strstr(n->sensor_text, "\"outcome\"")) { /* the world ended the run in this step: pass it on */
        n->done = k;
        bn_ack(n, k, n->req_t1, 0, n->sensor_text);
        return 1;
    }
    bn_step(n, n->req_t0, n->req_t1);
    if (n->error[0]) return 0;
    n->done = k;
    bn_ack(n, k, n->req_t1, 0, "");
    return 1;
}

/* ---- set-up ----------------------------------------------------------------------------------------- */
static const char BN_USAGE[] =
    "usage: gf_brain_node --network nest|spinnaker --profile paper|authors --input-mode events|dc "
    "--seed N --frame-us US --events-per-frame N --step-us US [--param NAME=VALUE ...] "
    "[--record-populations A,B] [--end-us US] [--lcm-url URL] [--run-id ID] [--config-digest HEX] "
    "[--idle-timeout S]\n"
    "The brain node of the distributed co-simulation (docs/distributed.md); `cosim nodes` prints its command.\n";

static int bn_usage(const char *why) {
    fprintf(stderr, "gf_brain_node: error: %s\n%s", why, BN_USAGE);
    return 2;
}

static int bn_int(const char *name, const char *text, int64_t lo, int64_t *out) {
    char *end;
    errno = 0;
    long long v = strtoll(text, &end, 10);
    if (errno || *end || end == text || v < lo) {
        fprintf(stderr, "gf_brain_node: error: %s must be an integer >= %lld (got '%s')\n", name, (long long)lo, text);
        return -1;
    }
    *out = v;
    return 0;
}

static int bn_parse(int argc, char **argv, bn_options *o) {
    *o = (bn_options){.network = GF_NETWORK_NEST, .profile = GF_PROFILE_PAPER, .input_mode = GF_INPUT_EVENTS,
                      .frame_us = 5000, .step_us = 5000, .events_per_frame = 1000, .idle_s = 10.0, .record = ""};
    for (int i = 1; i < argc; ++i) {
        const char *key = argv[i], *val = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(key, "--help") || !strcmp(key, "-h")) {
            fputs(BN_USAGE, stdout);
            return -1;
        }
        if (!val) return bn_usage("every option takes a value");
        ++i;
        int64_t v = 0;
        if (!strcmp(key, "--lcm-url")) o->url = val;
        else if (!strcmp(key, "--run-id")) o->run_id = val;
        else if (!strcmp(key, "--config-digest")) o->digest = val;
        else if (!strcmp(key, "--record-populations")) o->record = val;
        else if (!strcmp(key, "--network")) {
            if (!strcmp(val, "nest")) o->network = GF_NETWORK_NEST;
            else if (!strcmp(val, "spinnaker")) o->network = GF_NETWORK_SPINNAKER;
            else return bn_usage("--network must be nest or spinnaker");
        } else if (!strcmp(key, "--profile")) {
            if (!strcmp(val, "paper")) o->profile = GF_PROFILE_PAPER;
            else if (!strcmp(val, "authors")) o->profile = GF_PROFILE_AUTHORS;
            else return bn_usage("--profile must be paper or authors");
        } else if (!strcmp(key, "--input-mode")) {
            if (!strcmp(val, "events")) o->input_mode = GF_INPUT_EVENTS;
            else if (!strcmp(val, "dc")) o->input_mode = GF_INPUT_DC;
            else return bn_usage("--input-mode must be events or dc");
        } else if (!strcmp(key, "--seed")) {
            if (bn_int(key, val, 0, &v)) return 2;
            o->seed = (uint64_t)v;
        } else if (!strcmp(key, "--frame-us")) {
            if (bn_int(key, val, 1, &o->frame_us)) return 2;
        } else if (!strcmp(key, "--step-us")) {
            if (bn_int(key, val, GF_STEP_US, &o->step_us)) return 2;
        } else if (!strcmp(key, "--end-us")) {
            if (bn_int(key, val, 1, &o->end_us)) return 2;
        } else if (!strcmp(key, "--events-per-frame")) {
            if (bn_int(key, val, 1, &o->events_per_frame)) return 2;
        } else if (!strcmp(key, "--idle-timeout")) {
            char *end;
            o->idle_s = strtod(val, &end);
            if (*end || !(o->idle_s > 0)) return bn_usage("--idle-timeout must be a positive number of seconds");
        } else if (!strcmp(key, "--param")) {
            const char *eq = strchr(val, '=');
            char *end;
            if (!eq || eq == val || o->n_params == BN_MAX_PARAMS) return bn_usage("--param must be NAME=NUMBER");
            double value = strtod(eq + 1, &end);
            if (*end || end == eq + 1) return bn_usage("--param must be NAME=NUMBER");
            char *name = strdup(val);
            name[eq - val] = '\0';
            o->param_name[o->n_params] = name;
            o->param_value[o->n_params++] = value;
        } else {
            char why[300];
            snprintf(why, sizeof why, "unknown option %s", key);
            return bn_usage(why);
        }
    }
    return 0;
}

static int bn_open(bn_node *n, const bn_options *o) {
    char msg[GF_MSG_LEN];
    gf_config cfg;
    memset(n, 0, sizeof *n);
    n->opt = o;
    if (gf_config_init(&cfg, o->network, o->profile) != GF_OK) return bn_usage("bad network or profile");
    cfg.input_mode = o->input_mode;
    cfg.seed = o->seed;
    for (int i = 0; i < o->n_params; ++i)
        if (gf_config_set(&cfg, o->param_name[i], o->param_value[i], msg, sizeof msg) != GF_OK) return bn_usage(msg);
    if (gf_model_create(&cfg, &n->model, msg, sizeof msg) != GF_OK) return bn_usage(msg);
    if (gf_data_create(n->model, &n->data) != GF_OK) {
        fprintf(stderr, "gf_brain_node: error: cannot create the network state\n");
        return 1;
    }
    size_t frames = (size_t)((o->step_us + o->frame_us - 1) / o->frame_us) + 1;
    n->capacity = (size_t)o->events_per_frame * frames;
    if (n->capacity > gf_event_capacity(n->model)) n->capacity = gf_event_capacity(n->model);
    n->batch = malloc(n->capacity * sizeof *n->batch);
    n->n_pop = gf_population_count(n->model);
    n->record_pop = calloc((size_t)n->n_pop, sizeof *n->record_pop);
    n->counts_now = calloc((size_t)n->n_pop, sizeof *n->counts_now);
    n->counts = calloc((size_t)n->n_pop, sizeof *n->counts);
    n->spike_capacity = (size_t)gf_neuron_count(n->model) * (BN_RECORD_CHUNK_US / GF_STEP_US);
    n->spikes = malloc(n->spike_capacity * sizeof *n->spikes);
    gapfinder_network_activity_t *a = &n->activity;
    a->num_populations = (int16_t)n->n_pop;
    a->population = calloc((size_t)n->n_pop, sizeof *a->population);
    a->spike_count = calloc((size_t)n->n_pop, sizeof *a->spike_count);
    if (!n->batch || !n->record_pop || !n->counts_now || !n->counts || !n->spikes || !a->population ||
        !a->spike_count) {
        fprintf(stderr, "gf_brain_node: error: out of memory\n");
        return 1;
    }
    for (int p = 0; p < n->n_pop; ++p) {
        const char *name = gf_population_name(n->model, p);
        a->population[p] = (char *)name;
        size_t len = strlen(name);
        for (const char *r = o->record; *r;) { /* comma-separated names */
            size_t l = strcspn(r, ",");
            if (l == len && !strncmp(r, name, len)) n->record_pop[p] = 1;
            r += l + (r[l] == ',');
        }
    }
    gf_record_spikes(n->data, n->spikes, n->spike_capacity);
    n->lcm = lcm_create(o->url);
    if (!n->lcm) {
        fprintf(stderr, "gf_brain_node: error: cannot open LCM URL '%s' (udpm needs a multicast route)\n",
                o->url ? o->url : "(default)");
        return 1;
    }
    n->sub_events = lcm_subscribe(n->lcm, BN_CH_EVENTS, bn_on_events, n);
    n->sub_request = gapfinder_step_request_t_subscribe(n->lcm, BN_CH_REQUEST, bn_on_request, n);
    n->sub_ack = gapfinder_step_ack_t_subscribe(n->lcm, BN_CH_ACK, bn_on_ack, n);
    if (!n->sub_events || !n->sub_request || !n->sub_ack) {
        fprintf(stderr, "gf_brain_node: error: cannot subscribe on LCM URL '%s'\n", o->url ? o->url : "(default)");
        return 1;
    }
    lcm_subscription_set_queue_capacity(n->sub_events, BN_QUEUE_CAPACITY);
    gapfinder_step_request_t_subscription_set_queue_capacity(n->sub_request, BN_QUEUE_CAPACITY);
    gapfinder_step_ack_t_subscription_set_queue_capacity(n->sub_ack, BN_QUEUE_CAPACITY);
    return 0;
}

/* Back to the state before a run: network reset, no events, counters at zero. */
static void bn_leave_run(bn_node *n) {
    gf_reset(n->model, n->data);
    gf_clear_spike_record(n->data);
    if (n->run_id[0]) snprintf(n->served, sizeof n->served, "%s", n->run_id);
    n->run_id[0] = '\0';
    n->joined = n->stopped = n->have_req = n->free_run = 0;
    n->late_events = n->late_max_us = n->late_dropped = 0;
    n->late_sum_us = 0.0;
    n->done = BN_JOIN;
    n->sensor_step = BN_JOIN;
    n->sensor_text[0] = '\0';
    n->motor_seq = n->activity_seq = n->arrivals = n->malformed = 0;
    n->n_pending = 0;
    n->busy_s = 0.0;
}

/* Serve one run: 0 after STOP, 1 on a failure (reported to the master), 3 when the master went silent. */
static int bn_serve(bn_node *n) {
    bn_leave_run(n);
    while (!n->joined) lcm_handle_timeout(n->lcm, 1000);
    fprintf(stderr, "brain node: serving run %s\n", n->run_id);
    int finished = 0;
    int64_t reached = 0;
    double beat_s = 0.0;
    while (!n->stopped) {
        if (n->free_run) {
            if (n->opt->end_us <= 0) bn_fail(n, "real-time mode needs --end-us");
            else bn_wait(n, bn_free_tick(n, &finished, &reached, &beat_s));
        } else if (!bn_act(n)) {
            lcm_handle_timeout(n->lcm, BN_POLL_MS);
        }
        if (n->error[0]) {
            bn_ack(n, n->done + 1, 0, 1, n->error);
            fprintf(stderr, "brain node: failed: %s\n", n->error);
            return 1;
        }
        if (bn_now_s() - n->last_heard_s > n->opt->idle_s) {
            fprintf(stderr, "brain node: no request of run %s for %g s; the master is gone\n", n->run_id,
                    n->opt->idle_s);
            return 3;
        }
    }
    return 0;
}

static void bn_close(bn_node *n) {
    gapfinder_network_activity_t *a = &n->activity;
    free(a->spike_population);
    free(a->spike_neuron);
    free(a->spike_dt_us);
    free(a->population);
    free(a->spike_count);
    free(n->pending);
    free(n->batch);
    free(n->record_pop);
    free(n->counts_now);
    free(n->counts);
    free(n->spikes);
    if (n->lcm) {
        lcm_unsubscribe(n->lcm, n->sub_events);
        gapfinder_step_request_t_unsubscribe(n->lcm, n->sub_request);
        gapfinder_step_ack_t_unsubscribe(n->lcm, n->sub_ack);
        lcm_destroy(n->lcm);
    }
    gf_data_free(n->data);
    gf_model_free(n->model);
}

int main(int argc, char **argv) {
    bn_options opt;
    int status = bn_parse(argc, argv, &opt);
    if (status) return status < 0 ? 0 : status; /* -1: --help */
    bn_node node;
    status = bn_open(&node, &opt);
    if (status) return status;
    do {
        status = bn_serve(&node);
    } while (!opt.run_id && status != 1);
    bn_close(&node);
    for (int i = 0; i < opt.n_params; ++i) free((char *)opt.param_name[i]);
    return status;
}
