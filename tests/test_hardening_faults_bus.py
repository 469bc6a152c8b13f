"""How the bus and the master's link watch judge what arrives: sequence numbers (a duplicate is not a gap, a
reordered pair is not two lost packets, foreign numbers are not the sender's), the delay a link added, and a
subscriber whose process is busy (starved of CPU) losing nothing while its queue holds the messages."""

from __future__ import annotations

import time

import lcm

from cosim import channels, lcm_bus, lcm_codec
from cosim.benchmarks import lcm as bench
from cosim.lcm_bus import ChannelStats
from cosim.relay import WATCH_WINDOW, LinkWatch
from lcm_helpers import loopback_netns  # noqa: F401 (fixture)


def _follow(stats: ChannelStats, seqs: list[int]) -> list[int]:
    """The sequence numbers delivered, in order."""
    return [seq for seq in seqs if stats.note_seq(seq)]


def test_a_duplicate_is_counted_and_dropped_not_taken_for_a_gap():
    stats = ChannelStats()
    assert _follow(stats, [0, 1, 1, 2, 3, 3, 3, 4]) == [0, 1, 2, 3, 4]
    assert (stats.duplicates, stats.seq_gaps, stats.lost, stats.reordered, stats.last_seq) == (3, 0, 0, 0, 4)


def test_a_reordered_pair_is_one_late_packet_not_two_lost():
    stats = ChannelStats()
    assert _follow(stats, [0, 2, 1, 3, 6, 4, 5, 7]) == [0, 2, 1, 3, 6, 4, 5, 7]
    assert (stats.reordered, stats.lost, stats.seq_gaps, stats.duplicates) == (3, 0, 2, 0)
    # a late packet filling part of a gap: the rest of it stays lost, a second copy is a duplicate
    stats = ChannelStats()
    assert _follow(stats, [10, 15, 12, 12, 16]) == [10, 15, 12, 16]
    assert (stats.reordered, stats.lost, stats.duplicates, stats.seq_gaps) == (1, 3, 1, 1)
    assert _follow(stats, [11, 13, 14]) == [11, 13, 14] and (stats.lost, stats.reordered) == (0, 4)


def test_lost_packets_are_the_numbers_that_never_came():
    stats = ChannelStats(last_seq=-1)  # the sender starts at 0: a missing first packet is lost too
    assert _follow(stats, [1, 2, 5, 9]) == [1, 2, 5, 9]
    assert (stats.lost, stats.seq_gaps, stats.reordered) == (1 + 2 + 3, 3, 0)


def test_foreign_numbers_are_counted_and_dropped():
    source = ChannelStats()
    relayed = ChannelStats(source=source)
    assert _follow(source, [0, 1, 2]) == [0, 1, 2]
    # the relayed channel carries the source's packets: one may come before its source packet (3: two senders),
    # a number far beyond what the source has sent is another process's
    far = 2 + lcm_bus.SOURCE_LEAD + 1
    assert _follow(relayed, [0, 3, 1, 900_000, far, 2, 2]) == [0, 3, 1, 2]
    assert (relayed.foreign, relayed.duplicates, relayed.reordered, relayed.lost, relayed.last_seq) == (2, 1, 2, 0, 3)
    # without a source: a jump beyond the window is not a gap of this sender
    alone = ChannelStats(last_seq=-1)
    assert _follow(alone, [0, 1, lcm_bus.SEQ_WINDOW + 2, 2]) == [0, 1, 2]
    assert (alone.foreign, alone.lost, alone.seq_gaps) == (1, 0, 0)
    assert alone.figures() == {"received": 0, "duplicates": 0, "reordered": 0, "lost": 0, "foreign": 1,
                               "malformed": 0, "last_seq": 2}


def test_link_watch_measures_the_added_delay_and_counts_spikes():
    watch = LinkWatch(spike_us=7000)
    for seq in range(10):
        watch.sent(seq, seq * 5000)
    for seq, added in ((0, 2000), (2, 2000), (1, 8000), (3, 7000), (4, 7001), (5, 2000)):
        watch.arrived(seq, seq * 5000 + added)
    watch.arrived(5, 99_999)  # a second arrival of a number (the bus drops duplicates before): not measured again
    figures = watch.figures()
    assert figures == {"added_us_max": 8000, "added_us_mean": (2000 * 3 + 8000 + 7000 + 7001) / 6,
                       "delay_spikes": 2, "delay_spike_threshold_us": 7000}
    # an output packet before its input packet (two senders): measured when the input comes
    watch.arrived(10, 10 * 5000 + 9000)
    watch.sent(10, 10 * 5000)
    assert watch.figures()["added_us_max"] == 9000 and watch.figures()["delay_spikes"] == 3
    # the line's lost packets (6..9 never arrive) are forgotten once the arrivals are far past them
    watch.sent(11 + WATCH_WINDOW, 0)
    watch.arrived(11 + WATCH_WINDOW, 500)
    assert watch._on_line == {} and watch._early == {} and watch.figures()["added_us_max"] == 9000


def test_a_busy_subscriber_keeps_every_message_its_queue_holds(loopback_netns):
    # the process does not handle messages for 0.5 s (as when the machine starves it of CPU) while 1000 event
    # packets (5 s of frames) arrive: LCM's own read thread takes them off the socket, the bus's subscription
    # queues them all; a subscription with LCM's default queue keeps 30
    publisher = lcm_bus.open_lcm(lcm_bus.DEFAULT_URL)
    default_lcm = lcm.LCM(lcm_bus.DEFAULT_URL)
    default_got: list[bytes] = []
    default_lcm.subscribe(channels.EVENTS, lambda _c, data: default_got.append(data))
    got: list[int] = []
    with lcm_bus.Bus() as bus:
        stats = bus.subscribe(channels.EVENTS, lcm_codec.EventPacket, lambda _c, p: got.append(p.seq))
        packets = 1000
        for seq in range(packets):
            publisher.publish(channels.EVENTS, lcm_codec.encode_event_packet(bench.pattern_packet(seq, 300)))
        time.sleep(0.5)
        while bus.handle(0.2):
            pass
        while default_lcm.handle_timeout(50) > 0:
            pass
    assert got == list(range(packets)) and (stats.lost, stats.duplicates, stats.malformed) == (0, 0, 0)
    assert len(default_got) == 30
    assert lcm_bus.QUEUE_CAPACITY >= 2000  # 10 s of messages at one per 5 ms step
