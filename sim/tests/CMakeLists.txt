# Tests of tofpipe::sim, one line each (each names the equation it checks in its file comment).
