"""A fake middleware adapter with the same interface as the rospy one: no master needed.

``FakeAdapter.deliver(topic, msg)`` calls every callback subscribed to ``topic``, in the caller's thread;
publishers record what was published. The product drives systems in-process with the same class, so it lives in
:mod:`tf_node.transfer.inprocess`; the tests (and users testing their own TFs) know it by these names.
"""
from tf_node.transfer.inprocess import InProcessAdapter as FakeAdapter
from tf_node.transfer.inprocess import InProcessPublisher as FakePublisher
from tf_node.transfer.inprocess import resolve_name

__all__ = ["FakeAdapter", "FakePublisher", "resolve_name"]
