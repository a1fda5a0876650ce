"""The thesis's case studies, each driving tf_node and the bullet world end to end (``vdp``: section 3.1)."""
