"""The rospy adapter's subscriber guard, without a master (rospy.Subscriber is replaced)."""
import pytest
import rospy

from tf_node.ros.adapter import RosAdapter


def guarded_callback(monkeypatch, callback, shutting_down):
    made = {}
    monkeypatch.setattr(rospy, "Subscriber", lambda topic, msg_type, cb, **kwargs: made.setdefault("cb", cb))
    monkeypatch.setattr(rospy, "is_shutdown", lambda: shutting_down)
    RosAdapter().subscribe("/state", object, callback)
    return made["cb"]


def closed_topic(msg):
    raise rospy.ROSException("publish() to a closed topic")


def test_a_publish_to_a_closed_topic_at_shutdown_is_dropped_quietly(monkeypatch):
    guarded_callback(monkeypatch, closed_topic, shutting_down=True)("msg")  # no exception, no traceback


def test_the_same_error_while_running_is_raised(monkeypatch):
    with pytest.raises(rospy.ROSException, match="closed topic"):
        guarded_callback(monkeypatch, closed_topic, shutting_down=False)("msg")


def test_other_errors_are_raised_even_at_shutdown(monkeypatch):
    def broken(msg):
        raise ValueError("a bug")

    with pytest.raises(ValueError):
        guarded_callback(monkeypatch, broken, shutting_down=True)("msg")


def test_messages_reach_the_callback(monkeypatch):
    seen = []
    guarded_callback(monkeypatch, seen.append, shutting_down=False)("msg")
    assert seen == ["msg"]
