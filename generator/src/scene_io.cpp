// Placeholder: scene export and MoveIt / mesh import (written next).
