"""tf_node"""
