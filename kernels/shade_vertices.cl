/* Placeholder: the vertex kernel (issue 3). */
