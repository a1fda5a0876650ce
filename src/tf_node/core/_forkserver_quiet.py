"""Imported first by the learners' forkserver (:func:`tf_node.core.forkserver.preloaded_context`): it ignores
Ctrl-C while it imports torch, as the forkserver itself does once it runs, so a node stopped during those
seconds does not print the interrupted import's traceback."""
import signal

signal.signal(signal.SIGINT, signal.SIG_IGN)
