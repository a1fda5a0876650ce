# One parameter version from the learner host to the remote actor hosts (latched; tf_node.remote).
# The tensors are the model's floating parameters and buffers in state-dict order, flattened one after
# the other into ``data``; tensor i has shape dims[sum(ndims[:i]) : sum(ndims[:i+1])].
Header header
string run_id               # one per start of the learner host's tf_node: versions restart with it
uint64 version
float64 published_wall      # time.time() at publish (hosts on one clock: namespaces here, NTP across hosts)
string[] names
uint32[] ndims
uint32[] dims
float32[] data
