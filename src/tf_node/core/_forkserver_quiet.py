"""Imported first by the learners' forkserver (:func:`tf_node.core.forkserver.preloaded_context`).

It ignores Ctrl-C while it imports torch, as the forkserver itself does once it runs, so a node stopped during
those seconds does not print the interrupted import's traceback.

It also ends the server the moment its node dies. The learners it forks die with their parent, the server
(PR_SET_PDEATHSIG), but the server only ends when every holder of its "alive" pipe has closed it, and each
child it forks keeps a copy (multiprocessing passes it on so that a child could use the server too). A learner
therefore kept the server alive and the server the learner: after a SIGKILL of the node a learner that did not
notice its closed pipe by itself lived on (fault_tf_node_respawn under load: "learner process outlived its
node"; that learner was still alive 35 min later), and a forkserver's child outlives a SIGKILLed
parent in a 20-line reproduction with no tf_node code. PR_SET_PDEATHSIG on the server is no cure: it fires when
the *thread* that started the server ends, and a node may start it from a service's thread. So a watcher thread
polls the parent and exits at once (0.5 s in that reproduction); the fork of a learner copies only the forking
thread, so no learner inherits the watcher.
"""
import os
import signal
import threading
import time

signal.signal(signal.SIGINT, signal.SIG_IGN)

_NODE_PID = os.getppid()


def _exit_with_node(period_s: float = 0.05) -> None:
    while os.getppid() == _NODE_PID:
        time.sleep(period_s)
    os._exit(0)  # nothing of the server's needs flushing; its learners get SIGKILL from the kernel now


threading.Thread(target=_exit_with_node, name="tf_node-forkserver-watch", daemon=True).start()
