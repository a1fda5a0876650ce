# A batch of replay rows from a remote actor host to the learner host's replay memory (tf_node.remote).
# rows x sum(numels) float32 numbers, row-major; the columns in the order of ``fields``.
Header header
string host                 # the sending actor host (remote.host)
string run_id               # the learner run whose parameters the actors acted on ("" before the first)
uint64 parameter_version    # the newest snapshot version the rows were acted on
string[] fields             # replay field names (input_0.., target)
uint32[] numels             # numbers per row of each field
uint32 rows
float32[] data
