# nbgrader's configuration for the course folder that `make assignments` writes
# (assignments/ by default; tools/assignments.py copies this file there). nbgrader reads
# the nbgrader_config.py of the folder it runs in.
c = get_config()  # noqa: F821 - nbgrader's config loader defines get_config

c.CourseDirectory.course_id = "tdlib"
# What a learner finds where a solution region was: the same stub as in the course.
c.ClearSolutions.code_stub = {"python": "# YOUR CODE HERE\nraise NotImplementedError()"}
# The lessons' experiments run for up to a minute per cell on a 2-core server; nbgrader's
# default (30 s per cell) would mark a slow but correct notebook as failed.
c.Execute.timeout = 600
