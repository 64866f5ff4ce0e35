"""The documented limits of the description language (README, "Limits and bad input").

Each keeps a careless or hostile file from hanging the checker or eating the
machine; going over one is a :class:`~sensorplan.descriptions.errors.DescriptionError`
at the place concerned, never a crash.
"""

#: A description file larger than this is refused before it is read.
MAX_FILE_BYTES = 16 * 2**20
#: Characters in one quoted expression.
MAX_EXPRESSION_CHARS = 4096
#: Nesting of one expression's syntax tree (operators, calls, parentheses).
MAX_EXPRESSION_DEPTH = 64
#: Characters in a name (a declared name, or a sensor's, task's or model's).
MAX_NAME_CHARS = 100
#: Tokens of one sensor.
MAX_TOKENS = 1_000_000
#: Seconds a model's ``asks`` may ask of one sensor (a day).
MAX_SECONDS = 86_400.0
#: A value quoted in a message is cut to this many characters.
MESSAGE_VALUE_CHARS = 80
#: An error lists at most this many problems, then says how many more there are.
MAX_PROBLEMS_SHOWN = 100
