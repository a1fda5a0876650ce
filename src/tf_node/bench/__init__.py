"""The actor-loop benchmark (issue 6, thesis figures 7 and 8): ``python -m tf_node.bench.run``.

``run``           orchestrates the sweeps on a private roscore and writes ``results/bench/actor_loop.json`` + plots
``closed_loop``   one closed loop (a tf_node and its world nodes) and the figures of its measured window
``targets``       the thesis's figures, the targets and the key configuration's verdict
``report``        ``table.md`` and the figures, from a run or from its ``actor_loop.json`` (``--report``)
``world_client``  the world-state node of the closed loop (and the bare echo of the rospy floor)
``floors``        what the machine allows: bare forward, bare training step, bare rospy ping-pong
``checkpoint``    what a checkpoint costs the loop; ``bags``: bags as data sets, read speeds (make bag-bench)
``distributed``   learners and actor hosts across hosts (make distributed), on ``netns`` hosts of one machine
"""
