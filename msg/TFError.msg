# A transfer function that failed: to load, to declare its wiring, or at run time. On ~tf_errors, latched: a
# subscriber that connects later gets the last one only, and a TF that is fixed publishes nothing (no "cleared"
# message): ~status's flawed is the current list.
Header header
string file
string function            # empty when the whole file failed (import or compile error)
int32 line                 # 1-based, 0 when unknown
int32 offset               # column of a compile error, 0 otherwise
string kind                # import | compile | no_definition | duplicate | runtime | conversion
string severity            # error | warning
string message
